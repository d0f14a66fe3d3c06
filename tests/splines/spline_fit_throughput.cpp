// Throughput of the per-branch spline fitter: samples/s on wiggly and on pixel-staircase branches,
// and the cost of fitting a branch of 4N samples relative to N samples (should be about 4x).
#include <spt/spline_fit.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

struct Branch {
    std::vector<float> x, y, r;
};

// A smooth wandering path about 1 px per sample; `pixels` rounds it to integer skeleton pixels.
Branch make_branch(std::size_t n, bool pixels) {
    Branch b;
    double x = 0, y = 0;
    int lx = 1 << 30, ly = 1 << 30;
    for (std::size_t i = 0; b.x.size() < n; ++i) {
        const double h = 2.5 * std::sin(i / 40.0) + 0.8 * std::sin(i / 9.0) + 0.3 * std::sin(i / 3.1);
        x += std::cos(h);
        y += std::sin(h);
        double px = x, py = y, pr = 5 + 3 * std::sin(i / 30.0);
        if (pixels) {
            const int qx = static_cast<int>(std::lround(x)), qy = static_cast<int>(std::lround(y));
            if (qx == lx && qy == ly) continue;
            lx = qx;
            ly = qy;
            px = qx;
            py = qy;
            pr = std::round(pr);
        }
        b.x.push_back(static_cast<float>(px));
        b.y.push_back(static_cast<float>(py));
        b.r.push_back(static_cast<float>(pr));
    }
    return b;
}

struct Result {
    double seconds_per_fit;
    std::size_t splines, control_points, work;
};

Result time_fit(const Branch& b, double min_seconds) {
    spt::FitScratch scratch;
    spt::SplineList out;
    const spt::FitParams prm;
    std::size_t reps = 0;
    const auto t0 = std::chrono::steady_clock::now();
    double el = 0;
    std::size_t work = 0;
    do {
        out.clear();
        scratch.work = 0;
        spt::fit_branch(b.x.data(), b.y.data(), b.r.data(), b.x.size(), prm, scratch, out);
        work = scratch.work;
        ++reps;
        el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    } while (el < min_seconds);
    return {el / static_cast<double>(reps), out.size(), out.x.size(), work};
}

}  // namespace

int main(int argc, char** argv) {
    const double min_seconds = argc > 1 ? std::atof(argv[1]) : 0.3;
    for (bool pixels : {false, true}) {
        std::printf("%s branches\n", pixels ? "pixel-staircase" : "smooth");
        std::printf("%8s %10s %7s %6s %11s %9s %11s %9s\n", "samples", "us/fit", "splines", "CPs",
                    "samples/s", "t(4N)/t", "visits/smp", "w(4N)/w");
        double prev_t = 0, prev_w = 0;
        for (std::size_t n : {250u, 1000u, 4000u, 16000u, 64000u}) {
            const Branch b = make_branch(n, pixels);
            const Result r = time_fit(b, min_seconds);
            const double w = static_cast<double>(r.work);
            std::printf("%8zu %10.1f %7zu %6zu %11.3g %9.2f %11.1f %9.2f\n", n, r.seconds_per_fit * 1e6,
                        r.splines, r.control_points, static_cast<double>(n) / r.seconds_per_fit,
                        prev_t > 0 ? r.seconds_per_fit / prev_t : 0.0, w / static_cast<double>(n),
                        prev_w > 0 ? w / prev_w : 0.0);
            prev_t = r.seconds_per_fit;
            prev_w = w;
        }
    }
    // Typical skeleton branches: many short ones (5..300 samples), one scratch reused throughout.
    {
        std::vector<Branch> branches;
        std::size_t total = 0;
        unsigned seed = 1;
        for (int i = 0; i < 2000; ++i) {
            seed = seed * 1664525u + 1013904223u;
            const std::size_t n = 5 + (seed >> 8) % 296;
            branches.push_back(make_branch(n, (i & 1) != 0));
            total += n;
        }
        spt::FitScratch scratch;
        spt::SplineList out;
        std::size_t reps = 0;
        const auto t0 = std::chrono::steady_clock::now();
        double el = 0;
        do {
            out.clear();
            scratch.work = 0;
            for (const Branch& b : branches)
                spt::fit_branch(b.x.data(), b.y.data(), b.r.data(), b.x.size(), {}, scratch, out);
            ++reps;
            el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        } while (el < min_seconds);
        const double per = el / static_cast<double>(reps);
        std::printf("2000 short branches (%zu samples): %.1f ms, %.3g samples/s, %zu splines, %zu CPs, "
                    "%.1f visits/sample\n",
                    total, per * 1e3, static_cast<double>(total) / per, out.size(), out.x.size(),
                    static_cast<double>(scratch.work) / static_cast<double>(total));
    }
    return 0;
}

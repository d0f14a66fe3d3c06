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
    std::size_t splines, control_points;
};

Result time_fit(const Branch& b, double min_seconds) {
    spt::FitScratch scratch;
    spt::SplineList out;
    const spt::FitParams prm;
    std::size_t reps = 0;
    const auto t0 = std::chrono::steady_clock::now();
    double el = 0;
    do {
        out.clear();
        spt::fit_branch(b.x.data(), b.y.data(), b.r.data(), b.x.size(), prm, scratch, out);
        ++reps;
        el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    } while (el < min_seconds);
    return {el / static_cast<double>(reps), out.size(), out.x.size()};
}

}  // namespace

int main(int argc, char** argv) {
    const double min_seconds = argc > 1 ? std::atof(argv[1]) : 0.3;
    for (bool pixels : {false, true}) {
        std::printf("%s branches\n", pixels ? "pixel-staircase" : "smooth");
        std::printf("%10s %12s %10s %8s %14s %10s\n", "samples", "us/fit", "splines", "CPs", "samples/s",
                    "ratio(4x)");
        double prev = 0;
        for (std::size_t n : {250u, 1000u, 4000u, 16000u, 64000u}) {
            const Branch b = make_branch(n, pixels);
            const Result r = time_fit(b, min_seconds);
            std::printf("%10zu %12.1f %10zu %8zu %14.3g %10s", n, r.seconds_per_fit * 1e6, r.splines,
                        r.control_points, static_cast<double>(n) / r.seconds_per_fit, "");
            if (prev > 0) std::printf("\b\b\b\b\b\b\b\b\b\b%10.2f", r.seconds_per_fit / prev);
            std::printf("\n");
            prev = r.seconds_per_fit;
        }
    }
    return 0;
}

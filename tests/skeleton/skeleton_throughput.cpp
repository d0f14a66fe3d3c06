// Prints skeleton throughput in M bbox-pixels/s (not a ctest).
// Usage: skeleton_throughput [threads]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "shapes.hpp"
#include "spt/parallel.hpp"
#include "spt/skeleton.hpp"

using namespace spt;
using namespace spt::test;

namespace {

// Union of random discs, then the largest-ish blob is whatever they form (several CCs allowed).
Shape random_blobs(int w, int h, int count, double rmin, double rmax, unsigned seed) {
    Shape s(w, h);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(0, w), uy(0, h), ur(rmin, rmax);
    for (int i = 0; i < count; ++i) {
        const double cx = ux(rng), cy = uy(rng), r = ur(rng);
        const int x0 = std::max(0, static_cast<int>(cx - r)), x1 = std::min(w - 1, static_cast<int>(cx + r) + 1);
        const int y0 = std::max(0, static_cast<int>(cy - r)), y1 = std::min(h - 1, static_cast<int>(cy + r) + 1);
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x)
                if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) s.at(x, y) = 1;
    }
    // 1-pixel margin as the stage provides.
    for (int x = 0; x < w; ++x) s.at(x, 0) = s.at(x, h - 1) = 0;
    for (int y = 0; y < h; ++y) s.at(0, y) = s.at(w - 1, y) = 0;
    return s;
}

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void bench(const char* name, const std::vector<Shape>& shapes, int reps, int threads) {
    double pixels = 0;
    for (const auto& s : shapes) pixels += static_cast<double>(s.w) * s.h;
    std::vector<SkeletonScratch> scratch(static_cast<std::size_t>(resolve_threads(threads)));
    std::vector<BranchList> out(shapes.size());
    SkeletonParams p;
    // warm-up
    parallel_for(shapes.size(), threads, [&](int w, std::size_t i) {
        out[i].clear();
        skeletonize_shape(shapes[i].view(), p, scratch[static_cast<std::size_t>(w)], out[i]);
    });
    const double t0 = now();
    for (int r = 0; r < reps; ++r)
        parallel_for(shapes.size(), threads, [&](int w, std::size_t i) {
            out[i].clear();
            skeletonize_shape(shapes[i].view(), p, scratch[static_cast<std::size_t>(w)], out[i]);
        });
    const double dt = (now() - t0) / reps;
    std::size_t pts = 0, br = 0;
    for (const auto& b : out) {
        pts += b.x.size();
        br += b.branch_count();
    }
    std::printf("%-28s threads=%d shapes=%zu bbox-px=%.2fM time=%.2f ms  %.1f Mpx/s  (%zu branches, %zu points)\n",
                name, resolve_threads(threads), shapes.size(), pixels / 1e6, dt * 1e3, pixels / dt / 1e6, br, pts);
}

}  // namespace

int main(int argc, char** argv) {
    const int threads = argc > 1 ? std::atoi(argv[1]) : 1;
    {
        std::vector<Shape> v;
        v.push_back(random_blobs(512, 512, 60, 10, 60, 1));
        bench("512x512 random blobs", v, 20, 1);
    }
    {
        std::vector<Shape> v;
        for (unsigned i = 0; i < 16; ++i) v.push_back(random_blobs(512, 512, 60, 10, 60, 100 + i));
        bench("16 x 512x512 random blobs", v, 3, threads);
    }
    {
        std::vector<Shape> v;
        std::mt19937 rng(7);
        std::uniform_int_distribution<int> us(6, 40);
        for (int i = 0; i < 20000; ++i) {
            const int w = us(rng), h = us(rng);
            v.push_back(random_blobs(w, h, 3, 2, std::max(3, std::min(w, h) / 2), static_cast<unsigned>(i)));
        }
        bench("20000 small shapes 6..40", v, 5, threads);
    }
    {
        std::vector<Shape> v;
        for (int i = 0; i < 64; ++i) v.push_back(random_blobs(128, 128, 12, 5, 25, 1000u + static_cast<unsigned>(i)));
        bench("64 x 128x128 blobs", v, 10, threads);
    }
    return 0;
}

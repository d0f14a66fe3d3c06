// Benchmark (not a ctest): full render of a container's first channel on one thread (or T),
// best of N, then the sampler alone. Usage: render_cpu IN.spt [N] [T]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "spt/container.hpp"
#include "spt/render.hpp"

int main(int argc, char** argv) {
    if (argc < 2) return 64;
    const int reps = argc > 2 ? std::stoi(argv[2]) : 5;
    const spt::Document doc = spt::read_container(argv[1]);
    spt::RenderOptions opt;
    opt.threads = argc > 3 ? std::stoi(argv[3]) : 1;
    double best = 1e30;
    for (int r = 0; r < reps; ++r) {
        const auto t = std::chrono::steady_clock::now();
        const auto img = spt::render_channel(doc.channels[0], int(doc.width), int(doc.height), opt);
        best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count());
    }
    std::printf("full render on %d thread%s: %.2f ms (best of %d)\n", opt.threads, opt.threads == 1 ? "" : "s", best, reps);
    // The sampler alone: every spline of every node for the image (no repeated-spline skipping), best of N.
    const spt::Channel& ch = doc.channels[0];
    std::vector<spt::SplinePoint> samples;
    std::size_t count = 0;
    double best_sampling = 1e30;
    for (int r = 0; r < reps; ++r) {
        const auto t = std::chrono::steady_clock::now();
        count = 0;
        for (std::uint32_t n = 1; ch.has_splines && n < ch.tree.size(); ++n) {
            samples.clear();
            spt::sample_node(ch.splines, n, spt::kDefaultSampleSpacing, spt::PixelRect{0, 0, int(doc.width), int(doc.height)}, samples);
            count += samples.size();
        }
        best_sampling = std::min(best_sampling, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count());
    }
    std::printf("sampling alone: %.2f ms for %zu samples of %zu splines (best of %d)\n", best_sampling, count,
                ch.splines.degree.size(), reps);
    return 0;
}

// Benchmark (not a ctest): single-thread full render of a container's first channel, best of N.
// Usage: render_cpu IN.spt [N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "spt/container.hpp"
#include "spt/render.hpp"

int main(int argc, char** argv) {
    if (argc < 2) return 64;
    const int reps = argc > 2 ? std::stoi(argv[2]) : 5;
    const spt::Document doc = spt::read_container(argv[1]);
    spt::RenderOptions opt;
    opt.threads = 1;
    double best = 1e30;
    for (int r = 0; r < reps; ++r) {
        const auto t = std::chrono::steady_clock::now();
        const auto img = spt::render_channel(doc.channels[0], int(doc.width), int(doc.height), opt);
        best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count());
    }
    std::printf("single-thread full render: %.2f ms (best of %d)\n", best, reps);
    return 0;
}

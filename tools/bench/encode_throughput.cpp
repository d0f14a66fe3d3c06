// Encode throughput in the terms: ms per node and sum(node bbox area) / time.
// Usage: encode_throughput IMAGE [THREADS=0] [REPEATS=3]  -> one Markdown line.
#include <algorithm>
#include <chrono>
#include <iostream>

#include "spt/encode_stage.hpp"
#include "spt/parallel.hpp"

int main(int argc, char** argv) {
    if (argc < 2) {
        std::cerr << "usage: encode_throughput IMAGE [THREADS] [REPEATS]\n";
        return 64;
    }
    const int threads = argc > 2 ? std::stoi(argv[2]) : 0;
    const int repeats = argc > 3 ? std::stoi(argv[3]) : 3;
    double best = 1e30;
    spt::EncodeTimings best_t;
    spt::Document doc;
    for (int r = 0; r < repeats; ++r) {
        spt::EncodeTimings t;
        const auto start = std::chrono::steady_clock::now();
        doc = spt::encode_image(argv[1], spt::encode_preset("paper"), threads, &t);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        if (ms < best) best = ms, best_t = t;
    }
    double bbox_pixels = 0;
    std::size_t nodes = 0;
    for (const auto& c : doc.channels) {
        const auto& t = c.tree;
        for (std::size_t n = 1; n < t.size(); ++n) bbox_pixels += double(t.x1[n] - t.x0[n]) * double(t.y1[n] - t.y0[n]);
        nodes += t.size();
    }
    std::cout << "- in-process encode (paper preset, " << spt::resolve_threads(threads) << " threads, best of " << repeats
              << "): " << best << " ms for " << nodes << " nodes = " << best / double(nodes) << " ms/node; "
              << "sum of node bbox areas " << bbox_pixels / 1e6 << " M px = " << bbox_pixels / 1e6 / (best / 1000)
              << " M bbox-px/s overall, " << bbox_pixels / 1e6 / (best_t.skeletonize_ms / 1000)
              << " M bbox-px/s in skeletonize (" << best_t.skeletonize_ms << " ms), fit " << best_t.fit_ms
              << " ms, tree " << best_t.tree_ms << " ms\n";
}

// Max-tree construction speed and memory: camera tiled to SIZE x SIZE, one thread.
// Usage: tree_bench IMAGE [SIZE=2048] [REPEATS=7] -> one JSON line. Run it under the malloc
// settings of the `splinetree` front command, as bench_tree.py does (without them the node arrays
// land on 4 KiB pages, whose first writes cost ~30 ms more on this VM).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <string>

#include "spt/component_tree.hpp"
#include "spt/image_io.hpp"

namespace {
long max_rss_kib() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_maxrss;
}
}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::cerr << "usage: tree_bench IMAGE [SIZE] [REPEATS]\n";
        return 64;
    }
    const std::uint32_t size = argc > 2 ? std::stoul(argv[2]) : 2048;
    const int repeats = argc > 3 ? std::stoi(argv[3]) : 7;
    spt::ImageReadOptions options;
    options.to_gray = true;
    const spt::PlaneImage image = spt::read_image(argv[1], options);
    std::vector<std::uint16_t> tiled(std::size_t(size) * size);
    for (std::uint32_t y = 0; y < size; ++y)
        for (std::uint32_t x = 0; x < size; ++x)
            tiled[std::size_t(y) * size + x] = image.planes[0][(y % image.height) * image.width + (x % image.width)];

    const long rss_before = max_rss_kib();
    double best[2] = {1e30, 1e30};
    std::size_t nodes[2] = {0, 0};
    for (int r = 0; r < repeats; ++r) {
        for (int c = 0; c < 2; ++c) {
            const auto start = std::chrono::steady_clock::now();
            const auto tree = spt::build_component_tree(tiled.data(), size, size, image.bit_depth, spt::TreeKind::Max,
                                                        c == 0 ? 4 : 8);
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            best[c] = std::min(best[c], s);
            nodes[c] = tree.nodes.size();
        }
    }
    const long rss_after = max_rss_kib();
    const double pixels = double(size) * size;
    std::cout << "{\"size\": " << size << ", \"pixels\": " << std::size_t(pixels) << ", \"nodes4\": " << nodes[0]
              << ", \"nodes8\": " << nodes[1] << ", \"seconds4\": " << best[0] << ", \"seconds8\": " << best[1]
              << ", \"mpix_per_s4\": " << pixels / best[0] / 1e6 << ", \"mpix_per_s8\": " << pixels / best[1] / 1e6
              << ", \"peak_bytes_per_pixel\": " << double(rss_after - rss_before) * 1024.0 / pixels << "}\n";
    return 0;
}

// Rendering speed on a real container: full render (best of N), the naive disc-by-disc
// renderer once, and region re-renders after one-node edits, both uncached (re-rasterizing
// every node over the region) and from a shape cache (re-rasterizing only the edited node).
// Usage: render_bench IN.spt [N]
#include <algorithm>
#include <chrono>
#include <iostream>
#include <vector>

#include "spt/container.hpp"
#include "spt/render.hpp"

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::cerr << "usage: render_bench IN.spt [REPEATS]\n";
        return 64;
    }
    const int repeats = argc > 2 ? std::stoi(argv[2]) : 10;
    spt::Document doc = spt::read_container(argv[1]);
    const int w = int(doc.width), h = int(doc.height);
    spt::Channel& channel = doc.channels[0];
    spt::RenderOptions options;
    double full_ms = 1e30;
    std::vector<std::uint16_t> image;
    for (int r = 0; r < repeats; ++r) {
        const auto t = Clock::now();
        image = spt::render_channel(channel, w, h, options);
        full_ms = std::min(full_ms, ms_since(t));
    }
    auto t = Clock::now();
    const auto naive = spt::naive_render_channel(channel, w, h, options);
    const double naive_ms = ms_since(t);
    const bool naive_equal = naive == image;

    // The shape cache is built on the unedited geometry; the cached edits below replay the
    // uncached ones from the same starting point.
    t = Clock::now();
    spt::ShapeCache shapes = spt::build_shape_cache(channel, w, h, options);
    const double shape_cache_ms = ms_since(t);
    const std::size_t shape_cache_bytes = spt::shape_cache_bytes(shapes);
    std::size_t shape_runs = 0;
    for (const auto& r : shapes.runs) shape_runs += r.size();
    const std::vector<float> original_x = channel.splines.x;
    const std::vector<std::uint16_t> original_image = image;

    // One-node edits: shift 50 nodes' control points (spread over the tree) by one pixel each,
    // re-render the union of the node's old and new boxes, and check against a full render.
    // `edit(node)` runs after the move (the whole call is timed) and returns the time of its
    // cache-update part.
    struct EditTimes {
        int edits = 0;
        double total = 0, max = 0, update = 0;
        double mean() const { return edits ? total / edits : 0.0; }
    };
    const std::size_t n = channel.tree.size();
    const auto run_edits = [&](auto&& edit) {
        EditTimes times;
        for (std::size_t k = 1; k < n && times.edits < 50; k += std::max<std::size_t>(1, n / 50)) {
            const auto node = std::uint32_t(k);
            const std::uint32_t c0 = channel.splines.spline_cp_offset[channel.splines.node_spline_offset[node]];
            const std::uint32_t c1 = channel.splines.spline_cp_offset[channel.splines.node_spline_offset[node + 1]];
            if (c0 == c1) continue;
            for (std::uint32_t c = c0; c < c1; ++c) channel.splines.x[c] += 1.0f;
            const auto start = Clock::now();
            times.update += edit(node);
            const double ms = ms_since(start);
            times.total += ms;
            times.max = std::max(times.max, ms);
            ++times.edits;
        }
        return times;
    };

    const auto cache_start = Clock::now();
    spt::NodeBBoxCache cache = spt::build_bbox_cache(channel.splines, channel.tree.size(), w, h);
    const double cache_ms = ms_since(cache_start);
    const EditTimes uncached = run_edits([&](std::uint32_t node) {
        const spt::PixelRect before = cache.box[node];
        spt::update_bbox_cache(cache, channel.splines, node, w, h);
        spt::render_region(channel, w, h, spt::unite(before, cache.box[node]), options, image.data(), &cache);
        return 0.0;
    });
    const std::vector<std::uint16_t> edited_full = spt::render_channel(channel, w, h, options);
    const bool region_equal = edited_full == image;

    // The same edits again from the original geometry, now with the shape cache: only the
    // edited node is re-rasterized, the region is composited from cached runs. Same region
    // (old and new conservative boxes) as above, so the figures compare like for like.
    channel.splines.x = original_x;
    image = original_image;
    const EditTimes cached = run_edits([&](std::uint32_t node) {
        const spt::PixelRect before = shapes.box[node];
        const auto start = Clock::now();
        spt::update_shape_cache(shapes, channel, node, w, h);
        const double update_ms = ms_since(start);
        spt::render_region(channel, w, h, spt::unite(before, shapes.box[node]), options, image.data(), shapes);
        return update_ms;
    });
    const bool cached_equal = cached.edits == uncached.edits && spt::render_channel(channel, w, h, options) == image &&
                              image == edited_full;
    std::cout << nlohmann::json{{"nodes", n},
                                {"splines", channel.splines.degree.size()},
                                {"full_render_ms", full_ms},
                                {"naive_render_ms", naive_ms},
                                {"speedup_vs_naive", naive_ms / full_ms},
                                {"naive_equal", naive_equal},
                                {"bbox_cache_ms", cache_ms},
                                {"region_edits", uncached.edits},
                                {"region_rerender_mean_ms", uncached.mean()},
                                {"region_rerender_max_ms", uncached.max},
                                {"region_equal_full", region_equal},
                                {"shape_cache_build_ms", shape_cache_ms},
                                {"shape_cache_bytes", shape_cache_bytes},
                                {"shape_cache_runs", shape_runs},
                                {"cached_region_edits", cached.edits},
                                {"cached_region_rerender_mean_ms", cached.mean()},
                                {"cached_region_rerender_max_ms", cached.max},
                                {"cached_update_mean_ms", cached.edits ? cached.update / cached.edits : 0.0},
                                {"cached_region_equal_full", cached_equal}}
                     .dump()
              << "\n";
    return naive_equal && region_equal && cached_equal ? 0 : 1;
}

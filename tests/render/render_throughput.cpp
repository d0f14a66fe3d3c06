// Benchmark (not a ctest): full render, naive render and one-node region re-render of a
// synthetic ~30k-node channel over 512x512. Usage: render_throughput [nodes] [threads] [reps]
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "spt/parallel.hpp"
#include "spt/render.hpp"
#include "synthetic.hpp"

namespace {

double now_ms() {
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
    const std::size_t nodes = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 30000;
    const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
    const int reps = argc > 3 ? std::atoi(argv[3]) : 10;
    const int w = 512, h = 512;
    spt::Channel ch = spt::test::random_channel(2024, nodes, w, h, spt::TreeKind::Max, 0.002);
    std::printf("nodes %zu, splines %zu, control points %zu, threads %d\n", ch.tree.size(),
                ch.splines.degree.size(), ch.splines.x.size(), spt::resolve_threads(threads));
    spt::RenderOptions opt;
    opt.threads = threads;
    {
        // Work figures: samples, disc-rows (spans) and node bbox area summed over nodes.
        std::size_t samples = 0, spans = 0, area = 0, big = 0;
        std::vector<spt::SplinePoint> pts;
        spt::RasterScratch scratch;
        spt::NodeMask mask;
        const double t0 = now_ms();
        for (std::uint32_t n = 1; n < ch.tree.size(); ++n) {
            pts.clear();
            spt::sample_node(ch.splines, n, 0.5, spt::PixelRect{0, 0, w, h}, pts);
            samples += pts.size();
            for (const auto& p : pts) spans += static_cast<std::size_t>(2.0 * (p.r + 0.5) + 1.0);
            spt::rasterize_node(ch.splines, n, w, h, scratch, mask);
            const std::size_t a = static_cast<std::size_t>(mask.width) * mask.height;
            area += a;
            big += a > 10000;
        }
        std::printf("samples %zu, disc rows %zu, sum of node bbox areas %zu (%.1f x image), nodes > 10k px bbox %zu\n",
                    samples, spans, area, double(area) / (w * h), big);
        std::printf("rasterize_node over all nodes (1 thread, with mask output): %.1f ms\n", now_ms() - t0);
    }

    std::vector<std::uint16_t> image = spt::render_channel(ch, w, h, opt);  // warm-up
    double best = 1e30, sum = 0;
    for (int i = 0; i < reps; ++i) {
        const double t0 = now_ms();
        image = spt::render_channel(ch, w, h, opt);
        const double t = now_ms() - t0;
        best = std::min(best, t);
        sum += t;
    }
    std::printf("full render: %.2f ms mean, %.2f ms best\n", sum / reps, best);

    spt::RenderOptions one = opt;
    one.threads = 1;
    double t0 = now_ms();
    const std::clock_t c0 = std::clock();
    auto single = spt::render_channel(ch, w, h, one);
    for (int i = 1; i < reps; ++i) single = spt::render_channel(ch, w, h, one);
    const double single_cpu = 1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC / reps;
    const double single_ms = (now_ms() - t0) / reps;
    std::printf("full render, 1 thread: %.2f ms wall, %.2f ms CPU (mean of %d)\n", single_ms, single_cpu, reps);

    if (argc > 4) return 0;  // "render_throughput N T R fast": fast renders only (profiling)
    t0 = now_ms();
    const auto naive = spt::naive_render_channel(ch, w, h, opt);
    const double naive_ms = now_ms() - t0;
    std::printf("naive render: %.2f ms (%.1fx slower than the fast render)\n", naive_ms, naive_ms / best);
    if (naive != image || single != image) {
        std::printf("MISMATCH between renderers\n");
        return 1;
    }

    spt::NodeBBoxCache cache = spt::build_bbox_cache(ch.splines, ch.tree.size(), w, h);
    std::mt19937 rng(5);
    double region_sum = 0, region_max = 0;
    const int region_reps = 200;
    spt::RasterScratch scratch;
    spt::NodeMask before, after;
    for (int i = 0; i < region_reps; ++i) {
        const std::uint32_t node = 1 + static_cast<std::uint32_t>(rng() % (ch.tree.size() - 1));
        const double ta = now_ms();
        spt::rasterize_node(ch.splines, node, w, h, scratch, before);
        const std::uint32_t c0 = ch.splines.spline_cp_offset[ch.splines.node_spline_offset[node]];
        const std::uint32_t c1 = ch.splines.spline_cp_offset[ch.splines.node_spline_offset[node + 1]];
        for (std::uint32_t c = c0; c < c1; ++c) ch.splines.x[c] += 2.f;
        spt::rasterize_node(ch.splines, node, w, h, scratch, after);
        spt::update_bbox_cache(cache, ch.splines, node, w, h);
        const spt::PixelRect region =
            spt::unite({before.x0, before.y0, before.x0 + before.width, before.y0 + before.height},
                       {after.x0, after.y0, after.x0 + after.width, after.y0 + after.height});
        spt::render_region(ch, w, h, region, opt, image.data(), &cache);
        const double t = now_ms() - ta;
        region_sum += t;
        region_max = std::max(region_max, t);
    }
    std::printf("one-node edit + region re-render (incl. old/new shape bbox): %.3f ms mean, %.3f ms max\n",
                region_sum / region_reps, region_max);
    if (image != spt::render_channel(ch, w, h, opt)) {
        std::printf("MISMATCH after region re-renders\n");
        return 1;
    }
    t0 = now_ms();
    const spt::NodeBBoxCache fresh = spt::build_bbox_cache(ch.splines, ch.tree.size(), w, h);
    std::printf("bbox cache build: %.2f ms\n", now_ms() - t0);

    spt::RenderOptions interp = opt;
    interp.interpolate = true;
    t0 = now_ms();
    const auto smooth = spt::render_channel(ch, w, h, interp);
    std::printf("interpolated render: %.1f ms\n", now_ms() - t0);
    (void)smooth;
    (void)fresh;
    return 0;
}

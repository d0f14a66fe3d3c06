// Shape cache: per-node row runs, and region compositing from them (interactive editing).
#include <algorithm>
#include <bit>
#include <functional>
#include <string>

#include "paint_rules.hpp"
#include "raster_core.hpp"
#include "spt/errors.hpp"
#include "spt/parallel.hpp"
#include "spt/render.hpp"

namespace spt {

namespace {

using detail::check_channel;
using detail::has_shape;
using detail::painted;

// Regions from this many pixels are composited on several threads.
constexpr std::size_t kParallelPixels = std::size_t{1} << 16;
// A single-node update from this many control points is rasterized on several threads.
constexpr std::uint32_t kSplitControlPoints = 2048;

void check_cache(const ShapeCache& cache, const Channel& ch, int w, int h) {
    const std::size_t n = ch.tree.size();
    if (cache.box.size() != n || cache.extent.size() != n || cache.runs.size() != n)
        fail(kExitData, "shape cache holds " + std::to_string(cache.runs.size()) + " nodes, channel " +
                            ch.name + " has " + std::to_string(n));
    if (cache.width != w || cache.height != h)
        fail(kExitData, "shape cache was built for " + std::to_string(cache.width) + "x" +
                            std::to_string(cache.height) + ", not " + std::to_string(w) + "x" +
                            std::to_string(h));
}

std::uint32_t control_points(const Splines& sp, std::uint32_t first, std::uint32_t last) {
    return sp.spline_cp_offset[last] - sp.spline_cp_offset[first];
}

// Runs of splines [first, last) of `node`, appended to `out`: the samples render_channel
// uses (whole-image clip) through the same span rasterizer.
void raster_splines(const Splines& sp, std::uint32_t node, std::uint32_t first, std::uint32_t last, int w,
                    int h, double spacing, RasterScratch& scratch, std::vector<ShapeRun>& out) {
    const PixelRect image{0, 0, w, h};
    scratch.samples.clear();
    detail::sample_node_splines(sp, node, first, last, spacing, image, image, scratch.samples);
    detail::raster_runs(scratch.samples, image, scratch.rows,
                        [&](int y, int xb, int xe) { out.push_back({y, xb, xe}); });
}

PixelRect runs_extent(const std::vector<ShapeRun>& runs) {
    if (runs.empty()) return {};
    PixelRect e{runs.front().x_begin, runs.front().y, runs.front().x_end, runs.back().y + 1};
    for (const ShapeRun& r : runs) {
        e.x0 = std::min(e.x0, r.x_begin);
        e.x1 = std::max(e.x1, r.x_end);
    }
    return e;
}

// One node on one thread. `tmp` is reused so that `out` gets an exact-size allocation.
void raster_node(const Splines& sp, std::uint32_t node, int w, int h, double spacing, RasterScratch& scratch,
                 std::vector<ShapeRun>& tmp, std::vector<ShapeRun>& out) {
    tmp.clear();
    raster_splines(sp, node, sp.node_spline_offset[node], sp.node_spline_offset[node + 1], w, h, spacing, scratch,
                   tmp);
    out.assign(tmp.begin(), tmp.end());
}

// One big node on several threads: its splines in contiguous groups of about equal control
// point counts (a few per thread, claimed dynamically: raster cost also grows with the radius,
// which the counts do not see), each group rasterized alone, then the groups' runs merged per
// row. The union of discs does not depend on how the discs are grouped, and joining the
// overlapping or touching runs of the groups gives the maximal runs of the union, so the
// result equals raster_node's.
void raster_node_split(const Splines& sp, std::uint32_t node, int w, int h, double spacing, int threads,
                       std::vector<ShapeRun>& out) {
    const std::uint32_t s0 = sp.node_spline_offset[node], s1 = sp.node_spline_offset[node + 1];
    const std::size_t groups = std::min<std::size_t>(4 * static_cast<std::size_t>(threads), s1 - s0);
    std::vector<std::uint32_t> cut(groups + 1, s1);
    cut[0] = s0;
    const std::uint64_t total = control_points(sp, s0, s1);
    for (std::size_t g = 1, s = s0; g < groups; ++g) {
        while (s < s1 && std::uint64_t{control_points(sp, s0, static_cast<std::uint32_t>(s))} * groups < total * g) ++s;
        cut[g] = static_cast<std::uint32_t>(s);
    }
    std::vector<RasterScratch> scratch(static_cast<std::size_t>(threads));
    std::vector<std::vector<ShapeRun>> part(groups);
    parallel_for(groups, threads, [&](int worker, std::size_t g) {
        raster_splines(sp, node, cut[g], cut[g + 1], w, h, spacing, scratch[static_cast<std::size_t>(worker)], part[g]);
    });
    // Bucket the runs by row (counting sort), then per row by x_begin, and join.
    std::vector<std::uint32_t> first(static_cast<std::size_t>(h) + 1, 0);
    for (const auto& p : part)
        for (const ShapeRun& r : p) ++first[static_cast<std::size_t>(r.y) + 1];
    for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y) first[y + 1] += first[y];
    std::vector<ShapeRun> rows(first.back());
    {
        std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
        for (const auto& p : part)
            for (const ShapeRun& r : p) rows[fill[static_cast<std::size_t>(r.y)]++] = r;
    }
    out.clear();
    for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y) {
        ShapeRun* b = rows.data() + first[y];
        ShapeRun* e = rows.data() + first[y + 1];
        std::sort(b, e, [](const ShapeRun& u, const ShapeRun& v) { return u.x_begin < v.x_begin; });
        const std::size_t row_start = out.size();
        for (; b != e; ++b) {
            if (out.size() > row_start && b->x_begin <= out.back().x_end)
                out.back().x_end = std::max(out.back().x_end, b->x_end);
            else
                out.push_back(*b);
        }
    }
    out.shrink_to_fit();
}

// Marks pixels [a, b] (inclusive, band coordinates) of a band row as covered and paints those
// that were still uncovered with `level`.
inline void paint_run(std::uint64_t* bits, std::uint16_t* dst, std::int32_t a, std::int32_t b, std::uint16_t level) {
    const std::int32_t wa = a >> 6, wb = b >> 6;
    const std::uint64_t lo = ~std::uint64_t{0} << (a & 63), hi = ~std::uint64_t{0} >> (63 - (b & 63));
    for (std::int32_t k = wa; k <= wb; ++k) {
        std::uint64_t m = bits[k] & (k == wa ? lo : ~std::uint64_t{0}) & (k == wb ? hi : ~std::uint64_t{0});
        if (m == 0) continue;
        bits[k] &= ~m;
        std::uint16_t* base = dst + 64 * static_cast<std::size_t>(k);
        if (m == ~std::uint64_t{0}) {
            std::fill_n(base, 64, level);
            continue;
        }
        // Pixel by pixel: newly covered stretches average under 3 pixels, too short for a fill.
        do {
            base[std::countr_zero(m)] = level;
            m &= m - 1;
        } while (m != 0);
    }
}

struct BandScratch {
    std::vector<std::uint64_t> uncovered;  // one bit per band pixel, 1 = not painted yet
    std::vector<std::uint32_t> todo;       // runs of the current node that reach such a pixel
};

// Renders the pixels of `band` (inside the image) front to back from the cached runs of
// `nodes` (the node painted last first), with one "still uncovered" bit per pixel (32 KB for
// 512 x 512, so it stays in L1): every pixel is written once, and a run over covered pixels
// costs a word test per 64 pixels. Cost O(runs + covered px / 64 + band px) rather than
// O(covered px x overlap depth); the overlap depth is ~127 on the camera image.
void composite_band(const Channel& ch, const ShapeCache& cache, const std::vector<std::uint32_t>& nodes,
                    const PixelRect& band, int w, std::uint16_t* image, BandScratch& sc) {
    const std::int32_t bx = band.x0, by = band.y0, cw = band.x1 - band.x0;
    const std::size_t words = (static_cast<std::size_t>(cw) + 63) / 64;
    const std::size_t rows = static_cast<std::size_t>(band.y1 - band.y0);
    sc.uncovered.assign(words * rows, ~std::uint64_t{0});
    const std::uint64_t tail = (cw & 63) == 0 ? ~std::uint64_t{0} : (std::uint64_t{1} << (cw & 63)) - 1;
    const std::uint16_t root = ch.tree.level[0];
    for (std::size_t j = 0; j < rows; ++j) {
        sc.uncovered[j * words + words - 1] = tail;
        std::fill_n(image + (static_cast<std::size_t>(by) + j) * static_cast<std::size_t>(w) + bx, cw, root);
    }
    auto row_less = [](const ShapeRun& s, int y) { return s.y < y; };
    for (const std::uint32_t v : nodes) {
        const PixelRect& e = cache.extent[v];
        if (e.y1 <= band.y0 || e.y0 >= band.y1 || e.x1 <= band.x0 || e.x0 >= band.x1) continue;
        const std::vector<ShapeRun>& runs = cache.runs[v];
        const ShapeRun* first = runs.data();
        auto row_start = [&](int y) { return first + (std::lower_bound(runs.begin(), runs.end(), y, row_less) - runs.begin()); };
        const ShapeRun* r = e.y0 >= band.y0 ? first : row_start(band.y0);
        const ShapeRun* end = e.y1 <= band.y1 ? first + runs.size() : row_start(band.y1);
        // Shapes inside the band's columns (the usual case) need no clipping per run.
        const bool clip_x = e.x0 < band.x0 || e.x1 > band.x1;
        // Pass 1 (tests only): most runs of a late node lie on pixels already painted. Painting
        // is deferred to pass 2, which cannot change pass 1's answers: a node's runs are disjoint.
        sc.todo.resize(static_cast<std::size_t>(end - r));
        std::size_t nt = 0;
        const std::uint64_t* bits = sc.uncovered.data();
        for (const ShapeRun* q = r; q != end; ++q) {
            std::int32_t a = q->x_begin - bx, b = q->x_end - 1 - bx;
            if (clip_x) {
                a = std::max(a, 0);
                b = std::min(b, cw - 1);
                if (a > b) continue;
            }
            const std::uint64_t* row = bits + static_cast<std::size_t>(q->y - by) * words;
            const std::int32_t wa = a >> 6, wb = b >> 6;
            const std::uint64_t lo = ~std::uint64_t{0} << (a & 63), hi = ~std::uint64_t{0} >> (63 - (b & 63));
            const bool one = wa == wb;
            std::uint64_t any = (row[wa] & lo & (one ? hi : ~std::uint64_t{0})) | (row[wb] & hi & (one ? lo : ~std::uint64_t{0}));
            for (std::int32_t k = wa + 1; k < wb; ++k) any |= row[k];
            sc.todo[nt] = static_cast<std::uint32_t>(q - first);
            nt += any != 0 ? 1 : 0;
        }
        const std::uint16_t level = ch.tree.level[v];
        for (std::size_t t = 0; t < nt; ++t) {
            const ShapeRun& q = first[sc.todo[t]];
            const std::int32_t a = std::max(q.x_begin - bx, 0), b = std::min(q.x_end - 1 - bx, cw - 1);
            paint_run(sc.uncovered.data() + static_cast<std::size_t>(q.y - by) * words,
                      image + static_cast<std::size_t>(q.y) * static_cast<std::size_t>(w) + bx, a, b, level);
        }
    }
}

}  // namespace

ShapeCache build_shape_cache(const Channel& ch, int w, int h, const RenderOptions& opt) {
    check_channel(ch, w, h);
    const std::size_t n = ch.tree.size();
    ShapeCache cache;
    cache.width = w;
    cache.height = h;
    cache.max_spacing_px = opt.max_spacing_px;
    cache.box.assign(n, PixelRect{});
    cache.extent.assign(n, PixelRect{});
    cache.runs.resize(n);
    if (!ch.has_splines) return cache;
    const Splines& sp = ch.splines;
    std::vector<std::uint32_t> order;
    std::vector<std::uint32_t> cost(n, 0);
    for (std::size_t v = 0; v < n; ++v) {
        const auto node = static_cast<std::uint32_t>(v);
        cache.box[v] = node_bbox(sp, node, w, h);  // also validates the node's offsets
        if (v == 0 || !has_shape(ch, v)) continue;
        order.push_back(node);
        cost[v] = control_points(sp, sp.node_spline_offset[v], sp.node_spline_offset[v + 1]);
    }
    // Costly nodes first so that no thread is left with a big node at the end; every node
    // writes only its own slots, so the cache does not depend on the order or thread count.
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return cost[a] > cost[b]; });
    const int threads = std::min<int>(resolve_threads(opt.threads), static_cast<int>(order.size() / 4 + 1));
    std::vector<RasterScratch> scratch(static_cast<std::size_t>(threads));
    std::vector<std::vector<ShapeRun>> tmp(static_cast<std::size_t>(threads));
    parallel_for(order.size(), threads, [&](int worker, std::size_t i) {
        const std::uint32_t v = order[i];
        const auto t = static_cast<std::size_t>(worker);
        raster_node(sp, v, w, h, opt.max_spacing_px, scratch[t], tmp[t], cache.runs[v]);
        cache.extent[v] = runs_extent(cache.runs[v]);
    });
    return cache;
}

PixelRect update_shape_cache(ShapeCache& cache, const Channel& ch, std::uint32_t node, int w, int h, int threads) {
    check_channel(ch, w, h);
    check_cache(cache, ch, w, h);
    if (node >= ch.tree.size()) fail(kExitData, "node " + std::to_string(node) + " is not in channel " + ch.name);
    const PixelRect before = cache.extent[node];
    std::vector<ShapeRun>& runs = cache.runs[node];
    runs.clear();
    cache.box[node] = ch.has_splines ? node_bbox(ch.splines, node, w, h) : PixelRect{};  // validates offsets
    if (node != 0 && has_shape(ch, node)) {
        const Splines& sp = ch.splines;
        threads = std::min(resolve_threads(threads), 16);
        if (threads > 1 && control_points(sp, sp.node_spline_offset[node], sp.node_spline_offset[node + 1]) >= kSplitControlPoints) {
            raster_node_split(sp, node, w, h, cache.max_spacing_px, threads, runs);
        } else {
            // Per-thread buffers: a big node's samples are megabytes, not worth reallocating per edit.
            thread_local RasterScratch scratch;
            thread_local std::vector<ShapeRun> tmp;
            raster_node(sp, node, w, h, cache.max_spacing_px, scratch, tmp, runs);
        }
    }
    cache.extent[node] = runs_extent(runs);
    return unite(before, cache.extent[node]);
}

std::size_t shape_cache_bytes(const ShapeCache& cache) {
    std::size_t bytes = (cache.box.capacity() + cache.extent.capacity()) * sizeof(PixelRect) +
                        cache.runs.capacity() * sizeof(std::vector<ShapeRun>);
    for (const auto& r : cache.runs) bytes += r.capacity() * sizeof(ShapeRun);
    return bytes;
}

void render_region(const Channel& ch, int w, int h, PixelRect region, const RenderOptions& opt,
                   std::uint16_t* image, const ShapeCache& cache) {
    check_channel(ch, w, h);
    check_cache(cache, ch, w, h);
    if (opt.max_spacing_px != cache.max_spacing_px)
        fail(kExitData, "shape cache was built with another sample spacing");
    const PixelRect clip = intersect(region, PixelRect{0, 0, w, h});
    if (clip.empty()) return;
    if (opt.interpolate) {
        render_region(ch, w, h, region, opt, image, static_cast<const NodeBBoxCache*>(nullptr));
        return;
    }
    // The nodes whose shape meets the region, front to back (the node painted last first, i.e.
    // descending index, paint_rules.hpp): the first node to reach a pixel is render_channel's.
    std::vector<std::uint32_t> nodes;
    for (std::size_t v = ch.tree.size(); v-- > 1;)
        if (painted(ch, opt, v) && !intersect(cache.extent[v], clip).empty()) nodes.push_back(static_cast<std::uint32_t>(v));

    // Large regions (a big node moved or was removed) in row bands over the threads: bands are
    // disjoint, so the result does not depend on the split. Small ones are not worth a thread.
    const std::size_t rows = static_cast<std::size_t>(clip.y1 - clip.y0);
    const std::size_t pixels = static_cast<std::size_t>(clip.x1 - clip.x0) * rows;
    const int threads = pixels >= kParallelPixels ? std::min(resolve_threads(opt.threads), 16) : 1;
    if (threads == 1) {
        thread_local BandScratch scratch;
        composite_band(ch, cache, nodes, clip, w, image, scratch);
        return;
    }
    const std::size_t bands = std::min(rows, 2 * static_cast<std::size_t>(threads));
    std::vector<BandScratch> scratch(static_cast<std::size_t>(threads));
    parallel_for(bands, threads, [&](int worker, std::size_t i) {
        const PixelRect band{clip.x0, clip.y0 + static_cast<int>(rows * i / bands), clip.x1,
                             clip.y0 + static_cast<int>(rows * (i + 1) / bands)};
        composite_band(ch, cache, nodes, band, w, image, scratch[static_cast<std::size_t>(worker)]);
    });
}

}  // namespace spt

// Node rasterization and channel compositing.
#include "spt/render.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <numeric>
#include <string>

#include "paint_rules.hpp"
#include "raster_core.hpp"
#include "spt/errors.hpp"
#include "spt/parallel.hpp"

namespace spt {

namespace detail {
std::vector<std::uint16_t> render_interpolated(const Channel& channel, int w, int h,
                                               const std::vector<std::uint16_t>& flat,
                                               const RenderOptions& options);
}

using detail::check_channel;
using detail::check_image;
using detail::has_shape;
using detail::paint_key;
using detail::painted;

void rasterize_node(const Splines& splines, std::uint32_t node, int image_w, int image_h,
                    RasterScratch& scratch, NodeMask& out, double max_spacing_px) {
    check_image(image_w, image_h);
    scratch.samples.clear();
    sample_node(splines, node, max_spacing_px, PixelRect{0, 0, image_w, image_h}, scratch.samples);
    out.x0 = out.y0 = out.width = out.height = 0;
    out.inside.clear();
    // Runs arrive row by row; record them, then crop the mask to their extent.
    int minx = image_w, maxx = -1, miny = image_h, maxy = -1;
    std::vector<int> run_list;
    const bool any = detail::raster_runs(
        scratch.samples, PixelRect{0, 0, image_w, image_h}, scratch.rows, [&](int y, int xb, int xe) {
            run_list.push_back(y);
            run_list.push_back(xb);
            run_list.push_back(xe);
            minx = std::min(minx, xb);
            maxx = std::max(maxx, xe - 1);
            miny = std::min(miny, y);
            maxy = std::max(maxy, y);
        });
    if (!any || maxx < minx) return;
    out.x0 = minx;
    out.y0 = miny;
    out.width = maxx - minx + 1;
    out.height = maxy - miny + 1;
    out.inside.assign(static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height), 0);
    for (std::size_t i = 0; i < run_list.size(); i += 3) {
        std::uint8_t* row = out.inside.data() + static_cast<std::size_t>(run_list[i] - miny) * out.width;
        std::memset(row + (run_list[i + 1] - minx), 1, static_cast<std::size_t>(run_list[i + 2] - run_list[i + 1]));
    }
}

void naive_rasterize_node(const Splines& splines, std::uint32_t node, int image_w, int image_h,
                          std::vector<std::uint8_t>& full_mask, double max_spacing_px) {
    check_image(image_w, image_h);
    full_mask.assign(static_cast<std::size_t>(image_w) * static_cast<std::size_t>(image_h), 0);
    std::vector<SplinePoint> samples;
    sample_node(splines, node, max_spacing_px, PixelRect{0, 0, image_w, image_h}, samples);
    for (const SplinePoint& s : samples) {
        double R, R2;
        if (!detail::disc_valid(s, R, R2)) continue;
        int xl, xh, yl, yh;
        if (!detail::disc_range(s.x, R, 0, image_w - 1, xl, xh)) continue;
        if (!detail::disc_range(s.y, R, 0, image_h - 1, yl, yh)) continue;
        for (int py = yl; py <= yh; ++py) {
            const double dy = static_cast<double>(py) - s.y;
            const double dy2 = dy * dy;
            for (int px = xl; px <= xh; ++px)
                if (detail::covers(px, s.x, dy2, R2))
                    full_mask[static_cast<std::size_t>(py) * static_cast<std::size_t>(image_w) +
                              static_cast<std::size_t>(px)] = 1;
        }
    }
}

PixelRect node_shape_extent(const Splines& splines, std::uint32_t node, int image_w, int image_h,
                            const PixelRect* limit, double max_spacing_px) {
    check_image(image_w, image_h);
    return node_shape_extent(splines, node, PixelRect{0, 0, image_w, image_h}, limit, max_spacing_px);
}

PixelRect node_shape_extent(const Splines& splines, std::uint32_t node, const PixelRect& image,
                            const PixelRect* limit, double max_spacing_px) {
    detail::check_node(splines, node);
    if (image.empty()) return {};
    std::vector<SplinePoint> samples;
    int x0 = image.x1, y0 = image.y1, x1 = image.x0 - 1, y1 = image.y0 - 1;  // inclusive while gathering
    for (std::uint32_t s = splines.node_spline_offset[node]; s < splines.node_spline_offset[node + 1]; ++s) {
        samples.clear();
        detail::sample_node_splines(splines, node, s, s + 1, max_spacing_px, image, image, samples);
        for (const SplinePoint& p : samples) {
            double R, R2;
            if (!detail::disc_valid(p, R, R2)) continue;
            // The nearest row and column to the centre within the image; covers() adds the x and
            // y terms, so the column test is the row test with the axes swapped, bit for bit.
            const double py = detail::clampd(std::nearbyint(p.y), image.y0, image.y1 - 1);
            const double px = detail::clampd(std::nearbyint(p.x), image.x0, image.x1 - 1);
            int l, r, t, b;
            if (!detail::row_span(p.x, (py - p.y) * (py - p.y), R2, image.x0, image.x1 - 1, l, r)) continue;
            if (!detail::row_span(p.y, (px - p.x) * (px - p.x), R2, image.y0, image.y1 - 1, t, b)) continue;
            x0 = std::min(x0, l);
            x1 = std::max(x1, r);
            y0 = std::min(y0, t);
            y1 = std::max(y1, b);
        }
        if (limit != nullptr && x1 >= x0 && (x0 < limit->x0 || y0 < limit->y0 || x1 >= limit->x1 || y1 >= limit->y1))
            break;
    }
    if (x1 < x0) return {};
    return {x0, y0, x1 + 1, y1 + 1};
}

std::vector<std::uint8_t> node_mask(const Splines& splines, std::uint32_t node, int image_w,
                                    int image_h, double max_spacing_px) {
    check_image(image_w, image_h);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(image_w) * static_cast<std::size_t>(image_h), 0);
    std::vector<SplinePoint> samples;
    std::vector<double> diff;
    sample_node(splines, node, max_spacing_px, PixelRect{0, 0, image_w, image_h}, samples);
    detail::raster_runs(samples, PixelRect{0, 0, image_w, image_h}, diff, [&](int y, int xb, int xe) {
        std::memset(mask.data() + static_cast<std::size_t>(y) * image_w + xb, 1, static_cast<std::size_t>(xe - xb));
    });
    return mask;
}

namespace {

// Hash of a spline's degree, point count and end control points (equal splines, equal hashes;
// same_spline settles the rest). The words are multiplied independently, then mixed once.
std::uint64_t spline_hash(const Splines& sp, std::uint32_t s) {
    const std::uint32_t a = sp.spline_cp_offset[s], b = sp.spline_cp_offset[s + 1];
    std::uint64_t h = (std::uint64_t{sp.degree[s]} | std::uint64_t{b - a} << 8) * 0x243F6A8885A308D3ull;
    if (b != a) {
        auto bits = [](float v) { return std::uint64_t{std::bit_cast<std::uint32_t>(v)}; };
        const std::uint32_t e = b - 1;
        h ^= (bits(sp.x[a]) << 32 | bits(sp.y[a])) * 0x9E3779B97F4A7C15ull;
        h ^= (bits(sp.r[a]) << 32 | bits(sp.x[e])) * 0xC2B2AE3D27D4EB4Full;
        h ^= (bits(sp.y[e]) << 32 | bits(sp.r[e])) * 0x165667B19E3779F9ull;
    }
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ull;
    return h ^ (h >> 32);
}

bool same_spline(const Splines& sp, std::uint32_t a, std::uint32_t b) {
    const std::uint32_t a0 = sp.spline_cp_offset[a], b0 = sp.spline_cp_offset[b];
    const std::uint32_t n = sp.spline_cp_offset[a + 1] - a0;
    if (sp.degree[a] != sp.degree[b] || sp.spline_cp_offset[b + 1] - b0 != n) return false;
    for (std::uint32_t i = 0; i < n; ++i)  // bits, not values (-0 and NaN are not "equal" here)
        if (std::bit_cast<std::uint32_t>(sp.x[a0 + i]) != std::bit_cast<std::uint32_t>(sp.x[b0 + i]) ||
            std::bit_cast<std::uint32_t>(sp.y[a0 + i]) != std::bit_cast<std::uint32_t>(sp.y[b0 + i]) ||
            std::bit_cast<std::uint32_t>(sp.r[a0 + i]) != std::bit_cast<std::uint32_t>(sp.r[b0 + i]))
            return false;
    return true;
}

}  // namespace

// A node and its parent often carry bit-identical splines (the same skeleton branch fitted the
// same way): 43% of all splines on the paper camera container. Identical splines give
// identical discs, and the painter keeps the highest key over a pixel, so only the copy in
// the node that comes last in (key, index) order needs rasterizing: a copy is skipped when a
// painted parent or child holds the same spline and comes later. Chains of skips climb that
// order, so each group of copies keeps exactly its latest one: the image is unchanged.
bool detail::can_share_splines(const Channel& ch, const std::vector<std::uint8_t>& paints) {
    const Splines& sp = ch.splines;
    const NodeArrays& t = ch.tree;
    const std::size_t nodes = t.size();
    // Malformed ranges: no skipping (the sampler reports them).
    return ch.has_splines && t.parent.size() == nodes && paints.size() == nodes && t.child_offset.size() == nodes + 1 &&
           sp.node_spline_offset.size() == nodes + 1 &&
           std::is_sorted(sp.node_spline_offset.begin(), sp.node_spline_offset.end()) &&
           std::is_sorted(t.child_offset.begin(), t.child_offset.end()) && t.child_offset.back() <= t.children.size() &&
           sp.node_spline_offset.back() <= sp.degree.size();
}

// n's table of its own splines (open addressing, a power of two of at least twice as many
// slots) is built for its first later painted neighbour, whose splines are looked up in it. In
// a tree painted in index order those neighbours are n's children, so each spline is looked up
// once, in its parent's table.
void detail::repeated_splines_of(const Channel& ch, const std::vector<std::uint8_t>& paints, std::size_t n,
                                 std::uint8_t* flags) {
    const Splines& sp = ch.splines;
    const NodeArrays& t = ch.tree;
    const std::size_t nodes = t.size();
    const std::uint32_t first = sp.node_spline_offset[n], last = sp.node_spline_offset[n + 1];
    std::fill(flags, flags + (last - first), std::uint8_t{0});
    if (n == 0 || !paints[n] || first == last) return;
    constexpr std::uint32_t kEmpty = 0xFFFFFFFFu;
    // Slots hold a spline and its hash's high half, so a probe reads no other array.
    struct Slot {
        std::uint32_t spline, tag;
    };
    thread_local std::vector<Slot> slots;
    std::size_t mask = 0;
    // Flags the splines of n that the later painted neighbour m also holds.
    auto skip_shared = [&](std::size_t m) {
        if (m >= nodes || !paints[m] || paint_key(m) <= paint_key(n)) return;
        detail::check_node(sp, static_cast<std::uint32_t>(m));  // its control-point offsets, before hashing
        if (mask == 0) {
            detail::check_node(sp, static_cast<std::uint32_t>(n));
            slots.assign(std::bit_ceil(2 * std::size_t(last - first)), Slot{kEmpty, 0});
            mask = slots.size() - 1;
            for (std::uint32_t a = first; a < last; ++a) {
                const std::uint64_t h = spline_hash(sp, a);
                std::size_t at = h & mask;
                while (slots[at].spline != kEmpty) at = (at + 1) & mask;
                slots[at] = {a, static_cast<std::uint32_t>(h >> 32)};
            }
        }
        for (std::uint32_t b = sp.node_spline_offset[m]; b < sp.node_spline_offset[m + 1]; ++b) {
            const std::uint64_t h = spline_hash(sp, b);
            const std::uint32_t tag = static_cast<std::uint32_t>(h >> 32);
            for (std::size_t at = h & mask; slots[at].spline != kEmpty; at = (at + 1) & mask) {
                const std::uint32_t a = slots[at].spline;
                if (slots[at].tag == tag && !flags[a - first] && same_spline(sp, a, b)) flags[a - first] = 1;
            }
        }
    };
    skip_shared(t.parent[n]);
    for (std::uint32_t i = t.child_offset[n]; i < t.child_offset[n + 1]; ++i) skip_shared(t.children[i]);
}

std::vector<std::uint8_t> detail::repeated_splines(const Channel& ch, const std::vector<std::uint8_t>& paints,
                                                   int threads) {
    const Splines& sp = ch.splines;
    std::vector<std::uint8_t> skip(sp.degree.size(), 0);
    if (!can_share_splines(ch, paints)) return skip;
    parallel_for(
        ch.tree.size(), threads,
        [&](int, std::size_t n) { repeated_splines_of(ch, paints, n, skip.data() + sp.node_spline_offset[n]); }, 64);
    return skip;
}

namespace {

// What one worker has painted of the clip so far (see detail::CoverageView).
struct Coverage {
    PixelRect clip;
    std::size_t col_stride = 0, key_stride = 0;
    std::vector<std::uint64_t> bits;
    std::vector<std::uint32_t> keys;
    void reset(const PixelRect& c) {
        clip = c;
        const std::size_t cw = static_cast<std::size_t>(c.x1 - c.x0), ch = static_cast<std::size_t>(c.y1 - c.y0);
        const std::size_t words = (cw + 63) / 64;
        col_stride = ch + 8;
        key_stride = cw;  // keys are written only for pixels of spans, which lie within the clip
        bits.assign(words * col_stride, 0);
        keys.assign(key_stride * ch, 0);
    }
    detail::CoverageView view() { return {bits.data(), col_stride, keys.data(), key_stride, clip.y0}; }
};

// Renders `nodes` into the clip rect of `out` (a w x h image, the samples' view).
void render_nodes(const Channel& ch, int w, int h, const PixelRect& clip, const std::vector<std::uint32_t>& nodes,
                  const RenderOptions& opt, std::uint16_t* out) {
    std::vector<std::uint8_t> paints(ch.tree.size(), 0);
    for (std::uint32_t n : nodes) paints[n] = 1;
    const bool share = detail::can_share_splines(ch, paints);
    const std::size_t cw = static_cast<std::size_t>(clip.x1 - clip.x0);
    const std::size_t chh = static_cast<std::size_t>(clip.y1 - clip.y0);
    int threads = std::min(resolve_threads(opt.threads), 16);
    threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), nodes.size() / 4 + 1));
    struct alignas(64) Worker {  // own cache lines: the sample vectors grow all the time
        Coverage cov;
        std::vector<SplinePoint> samples;
        std::vector<std::uint8_t> skip;  // the current node's repeated splines
    };
    std::vector<Worker> workers(static_cast<std::size_t>(threads));
    parallel_for(static_cast<std::size_t>(threads), threads, [&](int, std::size_t t) { workers[t].cov.reset(clip); });
    // Descending keys: each worker claims nodes in list order, so its own nodes come to it
    // front to back too, and the highest key over a pixel wins in the merge below.
    std::vector<std::uint32_t> order(nodes);
    std::sort(order.begin(), order.end(),
              [](std::uint32_t a, std::uint32_t b) { return paint_key(a) > paint_key(b); });
    parallel_for(
        order.size(), threads,
        [&](int worker, std::size_t i) {
            const std::uint32_t n = order[i];
            Worker& wk = workers[static_cast<std::size_t>(worker)];
            wk.samples.clear();
            const std::uint32_t first = ch.splines.node_spline_offset[n], last = ch.splines.node_spline_offset[n + 1];
            // The node's repeated splines here, not in a pass before: the work spreads over
            // the workers with the nodes.
            if (share) {
                wk.skip.resize(last - first);
                detail::repeated_splines_of(ch, paints, n, wk.skip.data());
            }
            detail::sample_node_splines(ch.splines, n, first, last, opt.max_spacing_px, PixelRect{0, 0, w, h}, clip, wk.samples,
                                        share ? wk.skip.data() : nullptr);
            // Front to back: nodes come in descending key order, so the first node to cover a
            // pixel is the one the painter's algorithm leaves there, and a disc row over covered
            // pixels costs a word test (no union of discs per node).
            detail::paint_samples(wk.samples.data(), wk.samples.size(), clip, wk.cov.view(), paint_key(n));
        },
        1);
    parallel_for(
        chh, threads,
        [&](int, std::size_t j) {
            std::uint16_t* dst = out + (static_cast<std::size_t>(clip.y0) + j) * static_cast<std::size_t>(w) + clip.x0;
            for (std::size_t i = 0; i < cw; ++i) {
                std::uint32_t k = 0;
                for (const Worker& wk : workers) k = std::max(k, wk.cov.keys[j * wk.cov.key_stride + i]);
                dst[i] = ch.tree.level[k == 0 ? 0 : k - 1];
            }
        },
        16);
}

}  // namespace

std::vector<std::uint16_t> render_channel(const Channel& ch, int w, int h, const RenderOptions& opt) {
    check_channel(ch, w, h);
    std::vector<std::uint16_t> image(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), ch.tree.level[0]);
    if (w == 0 || h == 0) return image;
    std::vector<std::uint32_t> nodes;
    for (std::size_t n = 1; n < ch.tree.size(); ++n)
        if (painted(ch, opt, n)) nodes.push_back(static_cast<std::uint32_t>(n));
    render_nodes(ch, w, h, PixelRect{0, 0, w, h}, nodes, opt, image.data());
    if (opt.interpolate) return detail::render_interpolated(ch, w, h, image, opt);
    return image;
}

std::vector<std::uint16_t> naive_render_channel(const Channel& ch, int w, int h, const RenderOptions& opt) {
    check_channel(ch, w, h);
    std::vector<std::uint16_t> image(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), ch.tree.level[0]);
    std::vector<std::uint32_t> order;
    for (std::size_t n = 1; n < ch.tree.size(); ++n)
        if (painted(ch, opt, n)) order.push_back(static_cast<std::uint32_t>(n));
    // In tree order (paint_rules.hpp): the nodes as they are numbered.
    std::vector<std::uint8_t> mask;
    for (std::uint32_t n : order) {
        naive_rasterize_node(ch.splines, n, w, h, mask, opt.max_spacing_px);
        const std::uint16_t level = ch.tree.level[n];
        for (std::size_t p = 0; p < image.size(); ++p)
            if (mask[p] != 0) image[p] = level;
    }
    return image;
}

void render_region(const Channel& ch, int w, int h, PixelRect region, const RenderOptions& opt,
                   std::uint16_t* image, const NodeBBoxCache* cache) {
    check_channel(ch, w, h);
    const PixelRect clip = intersect(region, PixelRect{0, 0, w, h});
    if (clip.empty()) return;
    if (opt.interpolate) {
        const std::vector<std::uint16_t> full = render_channel(ch, w, h, opt);
        for (int y = clip.y0; y < clip.y1; ++y)
            std::copy_n(full.data() + static_cast<std::size_t>(y) * w + clip.x0, clip.x1 - clip.x0,
                        image + static_cast<std::size_t>(y) * w + clip.x0);
        return;
    }
    if (cache != nullptr && cache->box.size() != ch.tree.size())
        fail(kExitData, "bbox cache does not match the node count");
    std::vector<std::uint32_t> nodes;
    for (std::size_t n = 1; n < ch.tree.size(); ++n) {
        if (!painted(ch, opt, n)) continue;
        const PixelRect b = cache != nullptr ? cache->box[n] : node_bbox(ch.splines, static_cast<std::uint32_t>(n), w, h);
        if (!intersect(b, clip).empty()) nodes.push_back(static_cast<std::uint32_t>(n));
    }
    render_nodes(ch, w, h, clip, nodes, opt, image);
}

std::uint32_t covering_node(const Channel& ch, int w, int h, int x, int y, CoverRule rule,
                            const std::vector<PixelRect>* boxes) {
    check_image(w, h);
    const std::size_t n = ch.tree.size();
    if (x < 0 || y < 0 || x >= w || y >= h || n == 0 || !ch.has_splines) return 0;
    if (ch.splines.node_spline_offset.size() != n + 1)
        fail(kExitData, "channel " + ch.name + ": spline offsets do not match the node count");
    const bool painted_rule = rule == CoverRule::Painted;
    if (ch.tree.level.size() != n || (!painted_rule && ch.tree.depth.size() != n))
        fail(kExitData, "channel " + ch.name + ": node array size mismatch");
    const bool has_removed = ch.removed.size() == n;
    const bool use_boxes = boxes != nullptr && boxes->size() == n;
    const PixelRect clip{x, y, x + 1, y + 1};
    std::vector<SplinePoint> samples;
    auto covers_pixel = [&](std::uint32_t v) {
        if (!has_shape(ch, v)) return false;
        const PixelRect box = use_boxes ? (*boxes)[v] : node_bbox(ch.splines, v, w, h);
        if (x < box.x0 || x >= box.x1 || y < box.y0 || y >= box.y1) return false;
        samples.clear();
        detail::sample_node_splines(ch.splines, v, ch.splines.node_spline_offset[v], ch.splines.node_spline_offset[v + 1],
                                    kDefaultSampleSpacing, PixelRect{0, 0, w, h}, clip, samples);
        for (const SplinePoint& s : samples) {
            double R, R2;
            if (!detail::disc_valid(s, R, R2)) continue;
            const double dy = static_cast<double>(y) - s.y;
            if (detail::covers(static_cast<double>(x), s.x, dy * dy, R2)) return true;
        }
        return false;
    };
    if (painted_rule) {  // nodes are painted in tree order: the last covering node is the painted one
        for (std::uint32_t v = static_cast<std::uint32_t>(n); v-- > 1;)
            if (!(has_removed && ch.removed[v] != 0) && covers_pixel(v)) return v;
        return 0;
    }
    std::uint32_t best = 0;
    for (std::uint32_t v = 1; v < n; ++v)
        if ((best == 0 || ch.tree.depth[v] >= ch.tree.depth[best]) && covers_pixel(v)) best = v;
    return best;
}

}  // namespace spt

// Node selectors: per channel, a selector becomes a 0/1 mask over the channel's nodes.
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "spt/component_tree.hpp"
#include "spt/edit.hpp"
#include "spt/errors.hpp"
#include "spt/render.hpp"

namespace spt::edit {
namespace {

using Mask = std::vector<std::uint8_t>;

[[noreturn]] void bad(const std::string& file, const Selector& s, const std::string& message) {
    fail(kExitData, file + ": " + s.path + ": " + message);
}

// Pixel extent of a node's shape (inclusive), from its control points: a disc at a curve
// point (x, y, r) covers pixels with px >= x - r - 0.5, and x - r along the curve is a convex
// combination of the control points' x - r (same for the other sides).
struct Extent {
    double x0, y0, x1, y1;
    bool empty;
};

// Not inlined: in select_nodes the extent is live across calls, and GCC then kept the loop's
// running minima and maxima in stack slots (twice the selector's time).
[[gnu::noinline]] Extent shape_extent(const Channel& ch, std::uint32_t node) {
    Extent e{1e300, 1e300, -1e300, -1e300, true};
    if (!ch.has_splines) {
        const NodeArrays& t = ch.tree;
        return {double(t.x0[node]), double(t.y0[node]), double(t.x1[node]) - 1, double(t.y1[node]) - 1, false};
    }
    const Splines& s = ch.splines;
    // A node's control points are one contiguous range.
    const std::uint32_t begin = s.spline_cp_offset[s.node_spline_offset[node]];
    const std::uint32_t end = s.spline_cp_offset[s.node_spline_offset[node + 1]];
    double x0 = e.x0, y0 = e.y0, x1 = e.x1, y1 = e.y1;
    for (std::uint32_t i = begin; i < end; ++i) {
        const double r = double(s.r[i]) + 0.5;
        x0 = std::min(x0, double(s.x[i]) - r);
        y0 = std::min(y0, double(s.y[i]) - r);
        x1 = std::max(x1, double(s.x[i]) + r);
        y1 = std::max(y1, double(s.y[i]) + r);
    }
    return {x0, y0, x1, y1, end <= begin};
}

bool beyond_or_at(TreeKind kind, int level, int bound) { return kind == TreeKind::Max ? level >= bound : level <= bound; }

double attribute_value(const Document& doc, const NodeArrays& t, std::uint32_t n, Attribute a) {
    switch (a) {
        case Attribute::Area: return double(t.area[n]);
        case Attribute::AreaFraction: return double(t.area[n]) / (double(doc.width) * double(doc.height));
        case Attribute::Perimeter: return double(t.perimeter[n]);
        case Attribute::Circularity: return circularity(t, n);
        case Attribute::Complexity: return complexity(t, n);
        case Attribute::Level: return double(t.level[n]);
        case Attribute::Depth: return double(t.depth[n]);
    }
    return 0;
}

// The channel's current levels per pixel (pixel map if present, else rendered from splines).
std::vector<std::uint16_t> channel_levels(const Document& doc, const Channel& ch) {
    if (ch.pixel_node.size() == std::size_t(doc.width) * doc.height) return levels_from_pixel_map(ch.tree, ch.pixel_node, ch.removed);
    if (!ch.has_splines) return std::vector<std::uint16_t>(std::size_t(doc.width) * doc.height, ch.tree.level[0]);
    return render_channel(ch, int(doc.width), int(doc.height));
}

}  // namespace

long long smallest_node_at(const Document& doc, const Channel& ch, int x, int y) {
    if (x < 0 || y < 0 || std::uint32_t(x) >= doc.width || std::uint32_t(y) >= doc.height) return -1;
    if (ch.pixel_node.size() == std::size_t(doc.width) * doc.height)
        return ch.pixel_node[std::size_t(y) * doc.width + std::size_t(x)];
    return covering_node(ch, int(doc.width), int(doc.height), x, y, CoverRule::Deepest);
}

std::vector<std::uint8_t> select_nodes(const Document& doc, const Channel& ch, const Selector& s,
                                       const std::string& file) {
    const NodeArrays& t = ch.tree;
    const std::size_t n = t.size();
    Mask mask(n, 0);
    switch (s.kind) {
        case SelectorKind::All:
            std::fill(mask.begin(), mask.end(), 1);
            break;
        case SelectorKind::Ids:
            for (std::uint32_t id : s.ids) {
                if (id >= n)
                    bad(file, s, "node " + std::to_string(id) + " does not exist (channel " + ch.name + " has " +
                                     std::to_string(n) + " nodes)");
                mask[id] = 1;
            }
            break;
        case SelectorKind::Pixel: {
            // Rounded and checked as doubles: a huge or non-finite coordinate must not wrap into the image.
            const double rx = std::round(s.x), ry = std::round(s.y);
            if (!(rx >= 0.0 && ry >= 0.0 && rx < double(doc.width) && ry < double(doc.height)))
                bad(file, s, "pixel (" + nlohmann::json(s.x).dump() + ", " + nlohmann::json(s.y).dump() + ") is outside the " +
                                 std::to_string(doc.width) + "x" + std::to_string(doc.height) + " image");
            const int x = int(rx), y = int(ry);
            std::uint32_t node = std::uint32_t(smallest_node_at(doc, ch, x, y));
            if (s.has_at_level) {
                if (!beyond_or_at(ch.kind, t.level[node], s.at_level)) break;  // the pixel is not that bright/dark
                while (node != 0 && beyond_or_at(ch.kind, t.level[t.parent[node]], s.at_level)) node = t.parent[node];
            }
            mask[node] = 1;
            break;
        }
        case SelectorKind::Descendants: {
            const Mask base = select_nodes(doc, ch, s.operands[0], file);
            for (std::size_t i = 1; i < n; ++i) mask[i] = mask[t.parent[i]] | base[t.parent[i]];
            if (s.include_self)
                for (std::size_t i = 0; i < n; ++i) mask[i] |= base[i];
            break;
        }
        case SelectorKind::Ancestors: {
            const Mask base = select_nodes(doc, ch, s.operands[0], file);
            for (std::size_t i = n; i-- > 1;) mask[t.parent[i]] |= mask[i] | base[i];
            if (s.include_self)
                for (std::size_t i = 0; i < n; ++i) mask[i] |= base[i];
            break;
        }
        case SelectorKind::Levels:
            for (std::size_t i = 0; i < n; ++i) mask[i] = s.levels.contains(t.level[i]);
            break;
        case SelectorKind::Where:
            for (std::uint32_t i = 0; i < n; ++i) {
                bool all = true;
                for (const Predicate& p : s.predicates) all = all && p.range.contains(attribute_value(doc, t, i, p.attribute));
                mask[i] = all;
            }
            break;
        case SelectorKind::Layers: {
            const auto levels = channel_levels(doc, ch);
            const auto chosen = select_layers(levels.data(), levels.size(), doc.bit_depth, ch.kind, s.layers, s.interval);
            for (std::size_t i = 0; i < n; ++i) mask[i] = std::binary_search(chosen.begin(), chosen.end(), t.level[i]);
            break;
        }
        case SelectorKind::Inside: {
            // The control points bound the shape from outside: a bound inside the rectangle
            // settles it, and so does a bound that misses it. In between, the extent of the
            // covered pixels themselves (clipped to the image, as rendered; a shape wholly off the
            // image by its own extent) decides.
            auto within = [&](double x0, double y0, double x1, double y1) {
                return std::ceil(x0) >= s.rect[0] && std::ceil(y0) >= s.rect[1] && std::floor(x1) <= s.rect[2] &&
                       std::floor(y1) <= s.rect[3];
            };
            // The rectangle's pixels (inclusive bounds) as a half-open pixel rect, clamped so that
            // it converts to int; beyond the image's edge the clamp changes no answer.
            auto to_pixel = [&](double v, double limit) { return int(std::clamp(v, -1.0, limit + 1.0)); };
            const PixelRect limit{to_pixel(std::ceil(s.rect[0]), doc.width), to_pixel(std::ceil(s.rect[1]), doc.height),
                                  to_pixel(std::floor(s.rect[2]) + 1, doc.width),
                                  to_pixel(std::floor(s.rect[3]) + 1, doc.height)};
            for (std::uint32_t i = 0; i < n; ++i) {
                const Extent e = shape_extent(ch, i);
                if (e.empty) continue;
                if (within(e.x0, e.y0, e.x1, e.y1)) {
                    mask[i] = 1;
                    continue;
                }
                const bool misses = std::floor(e.x1) < s.rect[0] || std::floor(e.y1) < s.rect[1] ||
                                    std::ceil(e.x0) > s.rect[2] || std::ceil(e.y0) > s.rect[3];
                if (misses || !ch.has_splines) continue;  // without splines the extent is the CC's bbox
                PixelRect shape = node_shape_extent(ch.splines, i, int(doc.width), int(doc.height), &limit);
                if (shape.empty()) {
                    // Wholly off the image (moved there, e.g. to be brought back later): its own
                    // extent, within the control-point bound.
                    auto pixel = [](double v) { return int(std::clamp(v, -1073741824.0, 1073741824.0)); };
                    const PixelRect around{pixel(std::floor(e.x0)), pixel(std::floor(e.y0)), pixel(std::ceil(e.x1) + 1),
                                           pixel(std::ceil(e.y1) + 1)};
                    shape = node_shape_extent(ch.splines, i, around);
                }
                mask[i] = !shape.empty() && within(shape.x0, shape.y0, shape.x1 - 1, shape.y1 - 1);
            }
            break;
        }
        case SelectorKind::Union:
            for (const Selector& o : s.operands) {
                const Mask m = select_nodes(doc, ch, o, file);
                for (std::size_t i = 0; i < n; ++i) mask[i] |= m[i];
            }
            break;
        case SelectorKind::Intersect:
            std::fill(mask.begin(), mask.end(), 1);
            for (const Selector& o : s.operands) {
                const Mask m = select_nodes(doc, ch, o, file);
                for (std::size_t i = 0; i < n; ++i) mask[i] &= m[i];
            }
            break;
        case SelectorKind::Minus: {
            mask = select_nodes(doc, ch, s.operands[0], file);
            const Mask m = select_nodes(doc, ch, s.operands[1], file);
            for (std::size_t i = 0; i < n; ++i) mask[i] &= std::uint8_t(!m[i]);
            break;
        }
    }
    return mask;
}

}  // namespace spt::edit

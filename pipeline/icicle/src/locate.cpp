// locate: the chain of nodes containing a pixel, deepest first.
#include "spt/errors.hpp"
#include "spt/icicle.hpp"
#include "spt/render.hpp"

namespace spt {

namespace {

void check_pixel(const Channel& c, std::uint32_t w, std::uint32_t h, std::uint32_t x, std::uint32_t y) {
    if (c.tree.size() == 0) fail(kExitData, "channel " + c.name + " has no nodes");
    if (x >= w || y >= h)
        fail(kExitUsage, "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") is outside the " +
                             std::to_string(w) + "x" + std::to_string(h) + " image");
}

std::vector<std::uint32_t> chain_from(const NodeArrays& t, std::uint32_t node) {
    std::vector<std::uint32_t> chain{node};
    while (node != 0) {
        const std::uint32_t p = t.parent[node];
        if (p >= node) fail(kExitData, "node " + std::to_string(node) + ": parent is not before it");
        chain.push_back(p);
        node = p;
    }
    return chain;
}

}  // namespace

std::vector<std::uint32_t> locate_from_pixel_map(const Channel& c, std::uint32_t w, std::uint32_t h, std::uint32_t x,
                                                 std::uint32_t y) {
    check_pixel(c, w, h, x, y);
    if (c.pixel_node.size() != std::size_t(w) * h) fail(kExitData, "channel " + c.name + " has no pixel map");
    const std::uint32_t node = c.pixel_node[std::size_t(y) * w + x];
    if (node >= c.tree.size()) fail(kExitData, "channel " + c.name + ": pixel map names node " + std::to_string(node));
    return chain_from(c.tree, node);
}

std::vector<std::uint32_t> locate_from_splines(const Channel& c, std::uint32_t w, std::uint32_t h, std::uint32_t x,
                                               std::uint32_t y, const std::vector<PixelRect>* boxes) {
    check_pixel(c, w, h, x, y);
    const std::size_t n = c.tree.size();
    if (!c.has_splines || c.splines.node_spline_offset.size() != n + 1)
        fail(kExitData, "channel " + c.name + " has no splines");
    const std::uint32_t best = covering_node(c, int(w), int(h), int(x), int(y), CoverRule::Painted, boxes);
    return chain_from(c.tree, best);
}

}  // namespace spt

// Internal: which nodes a channel render paints and in which order. Shared by the rasterizing
// compositor (render.cpp) and the cached one (shape_cache.cpp) so the two cannot drift apart.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "spt/errors.hpp"
#include "spt/render.hpp"

namespace spt::detail {

inline void check_image(int w, int h) {
    if (w < 0 || h < 0) fail(kExitData, "negative image size");
}

inline void check_channel(const Channel& ch, int w, int h) {
    check_image(w, h);
    const std::size_t n = ch.tree.size();
    if (n == 0) fail(kExitData, "channel " + ch.name + " has no nodes");
    if (ch.tree.level.size() != n) fail(kExitData, "channel " + ch.name + ": level array size mismatch");
    if (!ch.removed.empty() && ch.removed.size() != n)
        fail(kExitData, "channel " + ch.name + ": removed array size mismatch");
    if (ch.has_splines && ch.splines.node_spline_offset.size() != n + 1)
        fail(kExitData, "channel " + ch.name + ": spline offsets do not match the node count");
}

inline bool has_shape(const Channel& ch, std::size_t n) {
    return ch.has_splines && ch.splines.node_spline_offset[n] != ch.splines.node_spline_offset[n + 1];
}

// Nodes that get painted (kept, in the subset, not the root, with at least one spline).
inline bool painted(const Channel& ch, const RenderOptions& opt, std::size_t n) {
    if (n == 0) return false;
    if (!ch.removed.empty() && ch.removed[n] != 0) return false;
    if (!opt.node_subset.empty() && (n >= opt.node_subset.size() || opt.node_subset[n] == 0)) return false;
    return has_shape(ch, n);
}

// Order-free form of the painter's algorithm. Nodes are painted in tree order, their index order:
// a parent before its children, and in a tree as the tree stage builds it, levels in order
// (ascending for a max-tree), because its nodes are numbered by level. So the last painted node
// over a pixel is the covering node of highest index, also after an edit sets a node's level
// below its parent's (the node then shows its new level, as in the pixel map). key = index + 1;
// key 0 means "not covered".
inline std::uint32_t paint_key(std::size_t node) { return static_cast<std::uint32_t>(node) + 1u; }

// Per spline: 1 if the painter may skip it because a painted parent or child of its node holds
// a bit-identical spline and is painted later (render.cpp). `paints` flags the painted nodes.
std::vector<std::uint8_t> repeated_splines(const Channel& ch, const std::vector<std::uint8_t>& paints, int threads);
// The same for node n's splines only, into flags[0 .. count); valid when can_share_splines.
void repeated_splines_of(const Channel& ch, const std::vector<std::uint8_t>& paints, std::size_t n, std::uint8_t* flags);
// False for arrays whose ranges do not hold together (nothing is then skipped).
bool can_share_splines(const Channel& ch, const std::vector<std::uint8_t>& paints);

}  // namespace spt::detail

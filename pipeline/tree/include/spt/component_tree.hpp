// Component trees (max-tree of upper level sets, min-tree of lower level sets) of one channel,
// their attributes, and the simplifications of the paper's tool (area filter, layer selection).
#pragma once

#include <cstdint>
#include <vector>

#include "spt/document.hpp"

namespace spt {

struct ComponentTree {
    NodeArrays nodes;                      // topologically sorted, root = 0
    std::vector<std::uint32_t> pixel_node; // per pixel: the smallest node containing it
};

// Non-recursive flooding with a bucket queue over levels (descend to a regional minimum of the
// key, then grow components upwards; in the style of Nister and Stewenius' linear-time MSER),
// on a padded copy so that neighbours need no bounds checks. Nodes numbered in increasing level
// order (decreasing for a min-tree), so parent[i] < i. Attributes: area, bbox, perimeter
// (4-connected pixel edges, image border included), depth. `bit_depth` (8 or 16) bounds the levels.
ComponentTree build_component_tree(const std::uint16_t* levels, std::uint32_t width, std::uint32_t height,
                                   int bit_depth, TreeKind kind, int connectivity);

// The paper's layer selection on the normalized cumulative histogram (DESIGN §4.1; reference
// SDMD find_layers): from the root level, with step s = d, select level i+s when the fraction of
// pixels in (i, i+s] exceeds tau, else grow s; tau found by bisection so that `layers` levels are
// selected (exactly when reachable, else the nearest count below). A selected level that no pixel
// has stands for the next level a pixel has (the same threshold set), and is counted once.
// Returned: the selected levels plus the root level (ascending). For a min-tree the scan runs from the maximum downwards.
// `interval` is in 8-bit units (scaled by 257 for 16-bit channels).
std::vector<std::uint16_t> select_layers(const std::uint16_t* levels, std::size_t count, int bit_depth,
                                         TreeKind kind, int layers, int interval);

// Removes the nodes with keep[n] == 0 (never the root): their pixels fall to the nearest kept
// ancestor, their children re-attach to it. Kept nodes keep their area, bbox and perimeter.
void simplify_tree(ComponentTree& tree, const std::vector<std::uint8_t>& keep);

// Quantizes the tree to the selected levels (which must hold the root's level): every node's
// level becomes the nearest selected level towards the root (the largest selected level <= its
// own for a max-tree, the smallest >= for a min-tree) and nodes that end up at their parent's
// level merge into it. The result is exactly the tree of the image quantized the same way
// (a connected operator: each selected threshold set is unchanged).
void quantize_tree_levels(ComponentTree& tree, const std::vector<std::uint16_t>& selected, TreeKind kind);

// Per-node attributes derived from the stored ones.
inline double circularity(const NodeArrays& t, std::size_t n) {
    const double p = double(t.perimeter[n]);
    return p > 0 ? 4.0 * 3.14159265358979323846 * double(t.area[n]) / (p * p) : 0.0;
}
inline double complexity(const NodeArrays& t, std::size_t n) {
    return t.area[n] > 0 ? double(t.perimeter[n]) / double(t.area[n]) : 0.0;
}

// The channel image rebuilt from the pixel map: level of each pixel's node, or with `removed`
// (per node, non-zero: removed by an edit) of its nearest ancestor that is not removed.
std::vector<std::uint16_t> levels_from_pixel_map(const NodeArrays& nodes, const std::vector<std::uint32_t>& pixel_node,
                                                 const std::vector<std::uint8_t>& removed = {});

}  // namespace spt

// A node's connected component (the node and all its descendants) as a cropped binary mask,
// read from the tree's pixel map in time linear in the node's bbox.
#pragma once

#include <cstdint>
#include <vector>

#include "spt/document.hpp"

namespace spt {

// Preorder numbering of the tree: node n's subtree holds exactly the nodes whose preorder
// rank lies in [first[n], end[n]). pixel_rank[p] = first[pixel_node[p]], so "p lies in the CC
// of n" is one range test.
struct SubtreeIndex {
    std::vector<std::uint32_t> first, end;
    std::vector<std::uint32_t> pixel_rank;
};

SubtreeIndex build_subtree_index(const NodeArrays& tree, const std::vector<std::uint32_t>& pixel_node);

struct CcMask {
    int width = 0, height = 0;        // crop size (bbox + margin on every side)
    int origin_x = 0, origin_y = 0;   // image coordinates of crop pixel (0, 0)
    std::vector<std::uint8_t> inside; // 1 = pixel of the CC
};

// Crops node n's CC to its bbox grown by `margin` zero pixels on every side (they may lie
// outside the image; they are always 0).
void extract_cc_mask(const NodeArrays& tree, const SubtreeIndex& index, std::uint32_t image_width,
                     std::uint32_t node, int margin, CcMask& out);

// Fills the holes of the mask (background components not connected to the crop border) with
// fewer than `max_hole_area` pixels: the small-hole filling applied to every CC before
// skeletonization, so that specks inside a shape do not turn its medial axis into a network
// of loops. Background connectivity is the dual of the shape's (4 for an 8-connected shape).
// Needs the zero margin ring that extract_cc_mask adds with margin >= 1.
void fill_small_holes(CcMask& mask, std::size_t max_hole_area, int shape_connectivity,
                      std::vector<std::int32_t>& scratch);

}  // namespace spt

#include "spt/cc_mask.hpp"

#include <algorithm>

namespace spt {

SubtreeIndex build_subtree_index(const NodeArrays& tree, const std::vector<std::uint32_t>& pixel_node) {
    const std::size_t n = tree.size();
    SubtreeIndex index;
    index.first.assign(n, 0);
    index.end.assign(n, 0);
    // Iterative DFS over the CSR children (trees of noise images are deep: no recursion).
    std::vector<std::uint32_t> stack;
    std::uint32_t rank = 0;
    if (n > 0) stack.push_back(0);
    while (!stack.empty()) {
        const std::uint32_t node = stack.back();
        stack.pop_back();
        index.first[node] = rank++;
        for (std::uint32_t c = tree.child_offset[node + 1]; c-- > tree.child_offset[node];) stack.push_back(tree.children[c]);
    }
    // A subtree's end is its first rank plus its node count.
    std::vector<std::uint32_t> size(n, 1);
    for (std::size_t i = n; i-- > 1;) size[tree.parent[i]] += size[i];
    for (std::size_t i = 0; i < n; ++i) index.end[i] = index.first[i] + size[i];
    index.pixel_rank.resize(pixel_node.size());
    for (std::size_t p = 0; p < pixel_node.size(); ++p) index.pixel_rank[p] = index.first[pixel_node[p]];
    return index;
}

void extract_cc_mask(const NodeArrays& tree, const SubtreeIndex& index, std::uint32_t image_width,
                     std::uint32_t node, int margin, CcMask& out) {
    const int x0 = int(tree.x0[node]), y0 = int(tree.y0[node]);
    const int bw = int(tree.x1[node]) - x0, bh = int(tree.y1[node]) - y0;
    out.width = bw + 2 * margin;
    out.height = bh + 2 * margin;
    out.origin_x = x0 - margin;
    out.origin_y = y0 - margin;
    out.inside.assign(std::size_t(out.width) * out.height, 0);
    const std::uint32_t lo = index.first[node], hi = index.end[node];
    for (int y = 0; y < bh; ++y) {
        const std::uint32_t* ranks = &index.pixel_rank[std::size_t(y0 + y) * image_width + x0];
        std::uint8_t* row = &out.inside[std::size_t(y + margin) * out.width + margin];
        for (int x = 0; x < bw; ++x) row[x] = std::uint8_t(ranks[x] - lo < hi - lo);
    }
}

void fill_small_holes(CcMask& mask, std::size_t max_hole_area, int shape_connectivity,
                      std::vector<std::int32_t>& scratch) {
    if (max_hole_area == 0 || mask.width < 3 || mask.height < 3) return;
    const int w = mask.width;
    const std::int32_t size = std::int32_t(w) * mask.height;
    std::uint8_t* m = mask.inside.data();
    // The background's connectivity is the dual of the shape's (4 for an 8-connected shape).
    const std::int32_t offsets[8] = {-1, 1, -w, w, -w - 1, -w + 1, w - 1, w + 1};
    const int count = shape_connectivity == 4 ? 8 : 4;
    constexpr std::uint8_t kOutside = 2, kHole = 3;
    // Floods the zero pixels connected to `start`, marking them `mark`, into scratch. With the
    // zero margin ring every step from a hole stays inside the crop, and the only steps that
    // wrap around a row join margin pixels to margin pixels, so no coordinate checks are needed.
    auto flood = [&](std::int32_t start, std::uint8_t mark) {
        scratch.clear();
        scratch.push_back(start);
        m[start] = mark;
        for (std::size_t head = 0; head < scratch.size(); ++head) {
            const std::int32_t p = scratch[head];
            for (int k = 0; k < count; ++k) {
                const std::int32_t q = p + offsets[k];
                if (q >= 0 && q < size && m[q] == 0) {
                    m[q] = mark;
                    scratch.push_back(q);
                }
            }
        }
    };
    flood(0, kOutside);  // the margin ring and everything it reaches
    for (std::int32_t p = 0; p < size; ++p) {
        if (m[p] != 0) continue;
        flood(p, kHole);
        if (scratch.size() < max_hole_area)
            for (const std::int32_t q : scratch) m[q] = 1;
    }
    for (std::int32_t p = 0; p < size; ++p) m[p] = m[p] == 1;
}

}  // namespace spt

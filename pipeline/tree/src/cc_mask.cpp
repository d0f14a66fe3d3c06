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

}  // namespace spt

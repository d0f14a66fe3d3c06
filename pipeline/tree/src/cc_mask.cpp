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
    if (max_hole_area == 0) return;
    const int w = mask.width, h = mask.height;
    std::uint8_t* m = mask.inside.data();
    // 2 marks background already visited. Every background component is flooded once; the
    // pixels of the current one sit in `scratch` so that a small hole can be filled in place.
    constexpr std::uint8_t kVisited = 2;
    const bool eight = shape_connectivity == 4;  // the background's connectivity is the dual
    for (int start = 0; start < w * h; ++start) {
        if (m[start] != 0) continue;
        scratch.clear();
        scratch.push_back(start);
        m[start] = kVisited;
        bool touches_border = false;
        for (std::size_t head = 0; head < scratch.size(); ++head) {
            const int p = scratch[head];
            const int x = p % w, y = p / w;
            if (x == 0 || y == 0 || x == w - 1 || y == h - 1) touches_border = true;
            for (int dy = -1; dy <= 1; ++dy) {
                for (int dx = -1; dx <= 1; ++dx) {
                    if ((dx == 0 && dy == 0) || (!eight && dx != 0 && dy != 0)) continue;
                    const int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                    const int q = qy * w + qx;
                    if (m[q] == 0) {
                        m[q] = kVisited;
                        scratch.push_back(q);
                    }
                }
            }
        }
        const bool fill = !touches_border && scratch.size() < max_hole_area;
        for (const int p : scratch) m[p] = fill ? 1 : kVisited;
    }
    for (int p = 0; p < w * h; ++p) m[p] = m[p] == 1;
}

}  // namespace spt

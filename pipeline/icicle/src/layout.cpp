// Icicle layout: exact node rectangles and the drawable items (narrow runs merged).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "spt/errors.hpp"
#include "spt/icicle.hpp"

namespace spt {

namespace {

void check_tree(const NodeArrays& t) {
    const std::size_t n = t.size();
    if (n == 0) fail(kExitData, "tree has no nodes");
    if (t.level.size() != n || t.area.size() != n)
        fail(kExitData, "tree arrays do not match the node count");
    if (t.parent[0] != 0) fail(kExitData, "node 0 is not the root");
    for (std::size_t i = 1; i < n; ++i)
        if (t.parent[i] >= i) fail(kExitData, "node " + std::to_string(i) + ": parent is not before it");
}

// |level - top level| in the direction of the tree.
inline std::uint32_t depth_of(TreeKind kind, std::uint16_t level, std::uint16_t top) {
    const int d = kind == TreeKind::Max ? int(level) - int(top) : int(top) - int(level);
    return d > 0 ? std::uint32_t(d) : 0u;
}

}  // namespace

int icicle_px(double x) { return static_cast<int>(std::floor(x + 0.5)); }

double IcicleLayout::y_of_level(std::uint16_t level) const {
    const std::uint32_t range = depth_of(kind, level_extreme, level_top);
    if (range == 0) return root_band;
    return root_band + (height - root_band) * double(depth_of(kind, level, level_top)) / double(range);
}

IcicleLayout layout_icicle(const NodeArrays& t, TreeKind kind, std::uint32_t top, double width, double height,
                           double root_band, double min_item_px) {
    check_tree(t);
    const std::size_t n = t.size();
    if (top >= n) fail(kExitUsage, "node " + std::to_string(top) + " is not in the tree (0.." + std::to_string(n - 1) + ")");
    IcicleLayout L;
    L.top = top;
    L.width = width;
    L.height = height;
    L.root_band = std::min(root_band, height);
    L.kind = kind;
    L.level_top = t.level[top];
    L.in_plot.assign(n, 0);
    L.in_plot[top] = 1;
    std::uint32_t deepest = 0;
    L.level_extreme = L.level_top;
    for (std::size_t i = top + 1; i < n; ++i) {
        if (!L.in_plot[t.parent[i]]) continue;
        L.in_plot[i] = 1;
        const std::uint32_t d = depth_of(kind, t.level[i], L.level_top);
        if (d > deepest) {
            deepest = d;
            L.level_extreme = t.level[i];
        }
    }
    // Children CSR in left-to-right order: (bbox x0, bbox y0, id).
    L.order_offset.assign(n + 1, 0);
    for (std::size_t i = top + 1; i < n; ++i)
        if (L.in_plot[i]) ++L.order_offset[t.parent[i] + 1];
    for (std::size_t i = 0; i < n; ++i) L.order_offset[i + 1] += L.order_offset[i];
    L.order.assign(L.order_offset[n], 0);
    {
        std::vector<std::uint32_t> fill(L.order_offset.begin(), L.order_offset.end() - 1);
        for (std::size_t i = top + 1; i < n; ++i)
            if (L.in_plot[i]) L.order[fill[t.parent[i]]++] = std::uint32_t(i);
    }
    // Children at least min_item_px wide first, then the narrower ones (which form one merged
    // run at the right), each group in spatial order (bbox x0, bbox y0, id).
    const bool has_bbox = t.x0.size() == n && t.y0.size() == n;
    const double top_area_px = width / double(std::max<std::uint64_t>(t.area[top], 1));
    for (std::size_t p = 0; p < n; ++p) {
        auto b = L.order.begin() + L.order_offset[p], e = L.order.begin() + L.order_offset[p + 1];
        if (e - b > 1)
            std::sort(b, e, [&](std::uint32_t a, std::uint32_t c) {
                const bool na = top_area_px * double(t.area[a]) < min_item_px;
                const bool nc = top_area_px * double(t.area[c]) < min_item_px;
                if (na != nc) return nc;
                if (has_bbox) {
                    if (t.x0[a] != t.x0[c]) return t.x0[a] < t.x0[c];
                    if (t.y0[a] != t.y0[c]) return t.y0[a] < t.y0[c];
                }
                return a < c;
            });
    }
    L.x0.assign(n, 0.0);
    L.x1.assign(n, 0.0);
    L.y0.assign(n, 0.0);
    L.y1.assign(n, 0.0);
    const double top_area = double(std::max<std::uint64_t>(t.area[top], 1));
    const double scale = width / top_area;
    L.x0[top] = 0;
    L.x1[top] = width;
    L.y0[top] = 0;
    L.y1[top] = L.root_band;
    // Parents come before children (parent[i] < i), so one pass in id order places everything.
    for (std::size_t p = top; p < n; ++p) {
        if (!L.in_plot[p]) continue;
        const double y_parent = L.y1[p];
        std::uint64_t cumulative = 0;
        for (std::uint32_t k = L.order_offset[p]; k < L.order_offset[p + 1]; ++k) {
            const std::uint32_t c = L.order[k];
            // Positions from cumulative integer areas: no drift along long sibling lists, and
            // each child's left edge is exactly the previous child's right edge.
            L.x0[c] = k == L.order_offset[p] ? L.x0[p] : L.x1[L.order[k - 1]];
            cumulative += t.area[c];
            // Clamped to the parent's bar: children whose areas add up past their parent's (a
            // damaged or pasted-into tree) stay inside it, and inside the panel.
            L.x1[c] = std::min(L.x1[p], L.x0[p] + scale * double(cumulative));
            // An edit can set a node's level beyond its parent's (set_level): its bar then has
            // no height, so that it and its subtree never reach into its ancestors' bars.
            L.y0[c] = y_parent;
            L.y1[c] = std::max(y_parent, L.y_of_level(t.level[c]));
        }
    }
    return L;
}

IcicleItems icicle_items(const IcicleLayout& L, const NodeArrays& t, double min_item_px) {
    const std::size_t n = t.size();
    IcicleItems it;
    it.member_offset.push_back(0);
    // Extreme depth reached in each subtree (for merged runs), and subtree sizes.
    std::vector<std::uint16_t> extreme(t.level.begin(), t.level.end());
    std::vector<std::uint32_t> subtree(n, 1);
    for (std::size_t i = n; i-- > L.top + 1;) {
        if (!L.in_plot[i]) continue;
        const std::uint32_t p = t.parent[i];
        if (L.kind == TreeKind::Max ? extreme[i] > extreme[p] : extreme[i] < extreme[p]) extreme[p] = extreme[i];
        subtree[p] += subtree[i];
    }
    std::vector<std::int32_t> item_of(n, -1);
    auto push = [&](double x0, double x1, double y0, double y1, std::uint32_t node, bool merged, std::uint32_t total) {
        const int ix0 = icicle_px(x0), ix1 = icicle_px(x1), iy0 = icicle_px(y0), iy1 = icicle_px(y1);
        if (ix1 <= ix0 || iy1 <= iy0) {
            it.members.resize(it.member_offset.back());
            return false;
        }
        if (!merged) item_of[node] = std::int32_t(it.node.size());
        it.x0.push_back(ix0);
        it.x1.push_back(ix1);
        it.y0.push_back(iy0);
        it.y1.push_back(iy1);
        it.node.push_back(node);
        it.merged.push_back(merged ? 1 : 0);
        it.merged_total.push_back(total);
        it.member_offset.push_back(std::uint32_t(it.members.size()));
        return true;
    };
    // Visit wide nodes top-down; a node is drawn on its own when at least min_item_px wide.
    std::vector<std::uint32_t> stack{L.top};
    it.members.push_back(L.top);
    push(L.x0[L.top], L.x1[L.top], L.y0[L.top], L.y1[L.top], L.top, false, 1);
    std::vector<std::uint32_t> wide;
    while (!stack.empty()) {
        const std::uint32_t p = stack.back();
        stack.pop_back();
        const std::uint32_t b = L.order_offset[p], e = L.order_offset[p + 1];
        std::uint32_t k = b;
        std::int32_t last_item = item_of[p];  // the item left of the next child (or the parent's)
        wide.clear();
        while (k < e) {
            const std::uint32_t c = L.order[k];
            if (L.x1[c] - L.x0[c] >= min_item_px) {
                it.members.push_back(c);
                if (push(L.x0[c], L.x1[c], L.y0[c], L.y1[c], c, false, 1)) {
                    last_item = std::int32_t(it.node.size() - 1);
                } else if (item_of[p] >= 0) {
                    // Less than a pixel tall (a small level step): folded into the item above.
                    item_of[c] = item_of[p];
                    it.fold_item.push_back(std::uint32_t(item_of[p]));
                    it.fold_node.push_back(c);
                    it.merged_total[std::size_t(item_of[p])] += 1;
                }
                wide.push_back(c);
                ++k;
                continue;
            }
            // A run of narrow siblings.
            std::uint32_t largest = c, total = 0;
            std::uint16_t ext = extreme[c];
            const double x0 = L.x0[c];
            double x1 = L.x1[c];
            const std::uint32_t run_begin = k;
            for (; k < e; ++k) {
                const std::uint32_t m = L.order[k];
                if (L.x1[m] - L.x0[m] >= min_item_px) break;
                it.members.push_back(m);
                total += subtree[m];
                x1 = L.x1[m];
                if (t.area[m] > t.area[largest]) largest = m;
                if (L.kind == TreeKind::Max ? extreme[m] > ext : extreme[m] < ext) ext = extreme[m];
            }
            // A run narrower than a pixel still gets one column when that column is free (the
            // next sibling starts further right, or none follows) and inside the parent.
            double draw_x1 = x1;
            if (icicle_px(x1) == icicle_px(x0)) {
                const int col = icicle_px(x0);
                const bool free_right = k == e || icicle_px(L.x0[L.order[k]]) > col;
                if (free_right && col + 1 <= icicle_px(L.x1[p])) draw_x1 = double(col) + 1.0;
            }
            if (!push(x0, draw_x1, L.y0[c], L.y_of_level(ext), largest, true, total) && last_item >= 0) {
                // No free pixel column: the run is folded into the item on its left (the
                // previous sibling, or the parent), whose SVG title lists it.
                for (std::uint32_t j = run_begin; j < k; ++j) {
                    it.fold_item.push_back(std::uint32_t(last_item));
                    it.fold_node.push_back(L.order[j]);
                }
                it.merged_total[std::size_t(last_item)] += total;
            }
        }
        // Depth-first, left to right (reverse push so the leftmost child pops first).
        for (auto w = wide.rbegin(); w != wide.rend(); ++w) stack.push_back(*w);
    }
    return it;
}

}  // namespace spt

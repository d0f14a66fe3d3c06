#include "spt/component_tree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace spt {
namespace {

constexpr std::uint32_t kUnset = std::numeric_limits<std::uint32_t>::max();

// Root of q's set, compressing the path behind it.
inline std::uint32_t find_root(std::uint32_t* zpar, std::uint32_t q) {
    std::uint32_t r = q;
    while (zpar[r] != r) r = zpar[r];
    while (zpar[q] != r) {
        const std::uint32_t next = zpar[q];
        zpar[q] = r;
        q = next;
    }
    return r;
}

template <int Connectivity>
void flood(std::uint32_t width, std::uint32_t height, const std::uint32_t* order,
           std::uint32_t* parent, std::uint32_t* zpar) {
    const std::size_t n = std::size_t(width) * height;
    const std::int64_t w = width;
    for (std::size_t i = n; i-- > 0;) {
        const std::uint32_t p = order[i];
        parent[p] = p;
        zpar[p] = p;
        const std::uint32_t x = p % width, y = p / width;
        auto visit = [&](std::uint32_t q) {
            if (zpar[q] == kUnset) return;
            const std::uint32_t r = find_root(zpar, q);
            if (r != p) {
                parent[r] = p;
                zpar[r] = p;
            }
        };
        const bool left = x > 0, right = x + 1 < width, up = y > 0, down = y + 1 < height;
        if (left) visit(p - 1);
        if (right) visit(p + 1);
        if (up) visit(std::uint32_t(p - w));
        if (down) visit(std::uint32_t(p + w));
        if constexpr (Connectivity == 8) {
            if (up && left) visit(std::uint32_t(p - w - 1));
            if (up && right) visit(std::uint32_t(p - w + 1));
            if (down && left) visit(std::uint32_t(p + w - 1));
            if (down && right) visit(std::uint32_t(p + w + 1));
        }
    }
}

}  // namespace

ComponentTree build_component_tree(const std::uint16_t* levels, std::uint32_t width, std::uint32_t height,
                                   int bit_depth, TreeKind kind, int connectivity) {
    const std::size_t n = std::size_t(width) * height;
    const int max_value = bit_depth == 8 ? 255 : 65535;
    ComponentTree result;
    if (n == 0) return result;

    // Sort key: the level for a max-tree, its complement for a min-tree, so that one
    // flooding engine serves both.
    std::vector<std::uint16_t> key_storage;
    const std::uint16_t* key = levels;
    if (kind == TreeKind::Min) {
        key_storage.resize(n);
        for (std::size_t p = 0; p < n; ++p) key_storage[p] = std::uint16_t(max_value - levels[p]);
        key = key_storage.data();
    }

    std::vector<std::uint32_t> order(n);
    {
        std::vector<std::uint32_t> start(std::size_t(max_value) + 2, 0);
        for (std::size_t p = 0; p < n; ++p) ++start[key[p] + 1];
        for (int v = 0; v <= max_value; ++v) start[v + 1] += start[v];
        for (std::size_t p = 0; p < n; ++p) order[start[key[p]]++] = std::uint32_t(p);
    }

    std::vector<std::uint32_t> parent(n);
    std::vector<std::uint32_t> zpar(n, kUnset);
    if (connectivity == 4)
        flood<4>(width, height, order.data(), parent.data(), zpar.data());
    else
        flood<8>(width, height, order.data(), parent.data(), zpar.data());

    // Canonicalize (parents before children in `order`), then number nodes in that order;
    // zpar's storage becomes the pixel-to-node map.
    std::vector<std::uint32_t>& pixel_node = zpar;
    NodeArrays& t = result.nodes;
    std::uint32_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t p = order[i];
        const std::uint32_t q = parent[p];
        if (key[parent[q]] == key[q]) parent[p] = parent[q];
        const std::uint32_t up = parent[p];
        if (up == p || key[up] != key[p]) {
            pixel_node[p] = count++;
            t.parent.push_back(up == p ? 0 : pixel_node[up]);
            t.level.push_back(levels[p]);
        } else {
            pixel_node[p] = pixel_node[up];
        }
    }
    order = {};
    parent = {};

    t.area.assign(count, 0);
    t.x0.assign(count, width);
    t.y0.assign(count, height);
    t.x1.assign(count, 0);
    t.y1.assign(count, 0);
    std::vector<std::int64_t> perimeter(count, 0);
    for (std::uint32_t y = 0; y < height; ++y) {
        const std::size_t row = std::size_t(y) * width;
        for (std::uint32_t x = 0; x < width; ++x) {
            const std::size_t p = row + x;
            const std::uint32_t node = pixel_node[p];
            ++t.area[node];
            t.x0[node] = std::min(t.x0[node], x);
            t.x1[node] = std::max(t.x1[node], x + 1);
            t.y0[node] = std::min(t.y0[node], y);
            t.y1[node] = std::max(t.y1[node], y + 1);
            // Each 4-neighbour edge: +1 while the neighbour is outside the CCs holding p
            // (lower key or off the image), -1 once the neighbour joins them (higher key);
            // equal keys share a node and cancel out. Summed over a CC this is its perimeter.
            const int k = key[p];
            int delta = 0;
            delta += x == 0 ? 1 : (key[p - 1] < k ? 1 : (key[p - 1] > k ? -1 : 0));
            delta += x + 1 == width ? 1 : (key[p + 1] < k ? 1 : (key[p + 1] > k ? -1 : 0));
            delta += y == 0 ? 1 : (key[p - width] < k ? 1 : (key[p - width] > k ? -1 : 0));
            delta += y + 1 == height ? 1 : (key[p + width] < k ? 1 : (key[p + width] > k ? -1 : 0));
            perimeter[node] += delta;
        }
    }
    for (std::uint32_t i = count; i-- > 1;) {
        const std::uint32_t up = t.parent[i];
        t.area[up] += t.area[i];
        t.x0[up] = std::min(t.x0[up], t.x0[i]);
        t.y0[up] = std::min(t.y0[up], t.y0[i]);
        t.x1[up] = std::max(t.x1[up], t.x1[i]);
        t.y1[up] = std::max(t.y1[up], t.y1[i]);
        perimeter[up] += perimeter[i];
    }
    t.perimeter.assign(perimeter.begin(), perimeter.end());
    t.depth.assign(count, 0);
    for (std::uint32_t i = 1; i < count; ++i) t.depth[i] = t.depth[t.parent[i]] + 1;
    build_children(t);
    result.pixel_node = std::move(pixel_node);
    return result;
}

void simplify_tree(ComponentTree& tree, const std::vector<std::uint8_t>& keep) {
    NodeArrays& t = tree.nodes;
    const std::size_t n = t.size();
    std::vector<std::uint32_t> rep(n);
    NodeArrays out;
    std::uint32_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (i == 0 || keep[i]) {
            rep[i] = count++;
            out.parent.push_back(i == 0 ? 0 : rep[t.parent[i]]);
            out.level.push_back(t.level[i]);
            out.area.push_back(t.area[i]);
            out.x0.push_back(t.x0[i]);
            out.y0.push_back(t.y0[i]);
            out.x1.push_back(t.x1[i]);
            out.y1.push_back(t.y1[i]);
            out.perimeter.push_back(t.perimeter[i]);
            out.depth.push_back(i == 0 ? 0 : out.depth[out.parent.back()] + 1);
        } else {
            rep[i] = rep[t.parent[i]];
        }
    }
    for (auto& node : tree.pixel_node) node = rep[node];
    build_children(out);
    t = std::move(out);
}

std::vector<std::uint16_t> select_layers(const std::uint16_t* levels, std::size_t count, int bit_depth,
                                         TreeKind kind, int layers, int interval) {
    const int max_value = bit_depth == 8 ? 255 : 65535;
    std::vector<double> cumulative(std::size_t(max_value) + 1, 0.0);
    for (std::size_t p = 0; p < count; ++p)
        cumulative[kind == TreeKind::Max ? levels[p] : max_value - levels[p]] += 1.0;
    int lowest = -1, highest = 0;
    for (int v = 0; v <= max_value; ++v) {
        if (cumulative[v] > 0) {
            if (lowest < 0) lowest = v;
            highest = v;
        }
    }
    for (int v = 1; v <= max_value; ++v) cumulative[v] += cumulative[v - 1];
    for (double& c : cumulative) c /= double(count);
    const int step = std::max(1, interval * (bit_depth == 8 ? 1 : 257));

    auto detect = [&](double tau, std::vector<int>* chosen) {
        int selected = 0;
        int i = lowest, s = step;
        while (i + s <= highest) {
            if (cumulative[i + s] - cumulative[i] > tau) {
                if (chosen) chosen->push_back(i + s);
                ++selected;
                i += s;
                s = step;
            } else {
                ++s;
            }
        }
        return selected;
    };

    // Bisection: the count falls as tau grows. Keep the best tau with count <= layers.
    double lo = 0.0, hi = 0.5, best_tau = 0.5;
    int best_count = detect(hi, nullptr);
    for (int iteration = 0; iteration < 100 && best_count != layers; ++iteration) {
        const double mid = 0.5 * (lo + hi);
        const int c = detect(mid, nullptr);
        if (c > layers) {
            lo = mid;
        } else {
            hi = mid;
            if (c > best_count || c == layers) {
                best_count = c;
                best_tau = mid;
            }
        }
    }
    std::vector<int> chosen{lowest};
    detect(best_tau, &chosen);
    std::vector<std::uint16_t> result;
    for (int k : chosen) result.push_back(std::uint16_t(kind == TreeKind::Max ? k : max_value - k));
    std::sort(result.begin(), result.end());
    result.erase(std::unique(result.begin(), result.end()), result.end());
    return result;
}

std::vector<std::uint16_t> levels_from_pixel_map(const NodeArrays& nodes, const std::vector<std::uint32_t>& pixel_node) {
    std::vector<std::uint16_t> out(pixel_node.size());
    for (std::size_t p = 0; p < out.size(); ++p) out[p] = nodes.level[pixel_node[p]];
    return out;
}

}  // namespace spt

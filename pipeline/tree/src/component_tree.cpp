#include "spt/component_tree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spt/errors.hpp"

namespace spt {
namespace {

constexpr std::uint32_t kUnset = std::numeric_limits<std::uint32_t>::max();
constexpr unsigned kNeighbourShift = 28;  // heap entries: pixel | next-neighbour index << 28
constexpr std::uint32_t kPixelMask = (1u << kNeighbourShift) - 1;

// Buckets of pending boundary pixels per key, with a two-level bitmap to find the lowest
// non-empty key fast for 8- and 16-bit keys alike.
class BoundaryQueue {
public:
    explicit BoundaryQueue(int max_key)
        : buckets_(std::size_t(max_key) + 1), words_((std::size_t(max_key) + 64) / 64, 0),
          summary_((words_.size() + 63) / 64, 0) {}

    void push(std::uint16_t key, std::uint32_t entry) {
        if (buckets_[key].empty()) {
            words_[key >> 6] |= 1ull << (key & 63);
            summary_[key >> 12] |= 1ull << ((key >> 6) & 63);
        }
        buckets_[key].push_back(entry);
    }
    bool empty() const {
        for (auto w : summary_)
            if (w) return false;
        return true;
    }
    // Pops an entry of the lowest key (call only when not empty).
    std::uint32_t pop_lowest() {
        std::size_t s = 0;
        while (summary_[s] == 0) ++s;
        const std::size_t word = s * 64 + std::size_t(__builtin_ctzll(summary_[s]));
        const std::size_t key = word * 64 + std::size_t(__builtin_ctzll(words_[word]));
        auto& bucket = buckets_[key];
        const std::uint32_t entry = bucket.back();
        bucket.pop_back();
        if (bucket.empty()) {
            words_[word] &= ~(1ull << (key & 63));
            if (words_[word] == 0) summary_[s] &= ~(1ull << (word & 63));
        }
        return entry;
    }

private:
    std::vector<std::vector<std::uint32_t>> buckets_;
    std::vector<std::uint64_t> words_, summary_;
};

struct Flooded {
    std::vector<std::uint32_t> parent;  // per node, in creation order; root's is itself
    std::vector<std::uint16_t> key;
};

// Non-recursive flooding (in the style of Nister and Stewenius' linear-time MSER): descend
// to a regional minimum of the key, then grow components upwards through a bucket queue. The
// image is visited in a spatially coherent order, which keeps the working set in cache (a
// level-sorted union-find touches the image at random). Builds the tree of lower level sets
// of `key`; pixel_node gets each pixel's node in creation order.
template <int Connectivity>
Flooded flood(const std::uint16_t* levels, bool invert, std::uint32_t width, std::uint32_t height, int max_key,
              std::vector<std::uint32_t>& pixel_node) {
    // Work on a copy padded by one pixel on every side whose border is marked as reached:
    // neighbours then need neither bounds checks nor coordinates (no division per pixel).
    const std::uint32_t pw = width + 2;
    const std::size_t padded = std::size_t(pw) * (height + 2);
    std::vector<std::uint16_t> pkey(padded, 0);
    std::vector<std::uint8_t> reached(padded, 1);
    for (std::uint32_t y = 0; y < height; ++y) {
        const std::size_t row = std::size_t(y + 1) * pw + 1;
        const std::uint16_t* src = levels + std::size_t(y) * width;
        std::uint16_t* dst = pkey.data() + row;
        if (invert)
            for (std::uint32_t x = 0; x < width; ++x) dst[x] = std::uint16_t(max_key - src[x]);
        else
            std::copy(src, src + width, dst);
        std::fill(reached.begin() + std::ptrdiff_t(row), reached.begin() + std::ptrdiff_t(row + width), 0);
    }
    pixel_node.assign(padded, 0);
    const std::int32_t w = std::int32_t(pw);
    constexpr int kCount = Connectivity;
    const std::int32_t offset[8] = {1, w, -1, -w, w + 1, w - 1, -w - 1, -w + 1};

    Flooded out;
    BoundaryQueue queue(max_key);
    struct Open {
        std::uint32_t node;
        std::uint16_t key;
    };
    std::vector<Open> stack;
    auto new_node = [&](std::uint16_t k) {
        out.key.push_back(k);
        out.parent.push_back(kUnset);
        return std::uint32_t(out.key.size() - 1);
    };

    std::uint32_t p = pw + 1;  // pixel (0, 0)
    int next = 0;
    reached[p] = 1;
    stack.push_back({new_node(pkey[p]), pkey[p]});
    for (;;) {
        bool descended = false;
        const std::uint16_t kp = pkey[p];
        for (; next < kCount; ++next) {
            const std::uint32_t q = std::uint32_t(std::int32_t(p) + offset[next]);
            if (reached[q]) continue;
            reached[q] = 1;
            if (pkey[q] < kp) {
                // A lower neighbour: park p (resuming after this neighbour) and go down first.
                queue.push(kp, p | std::uint32_t(next + 1) << kNeighbourShift);
                p = q;
                next = 0;
                stack.push_back({new_node(pkey[q]), pkey[q]});
                descended = true;
                break;
            }
            queue.push(pkey[q], q);
        }
        if (descended) continue;
        pixel_node[p] = stack.back().node;
        if (queue.empty()) break;
        const std::uint32_t entry = queue.pop_lowest();
        p = entry & kPixelMask;
        next = int(entry >> kNeighbourShift);
        const std::uint16_t k = pkey[p];
        // Close every open component below k: each either merges into the one beneath it or
        // gets a new parent node at level k.
        while (stack.back().key < k) {
            const Open top = stack.back();
            stack.pop_back();
            if (stack.empty() || k < stack.back().key) {
                const std::uint32_t id = new_node(k);
                out.parent[top.node] = id;
                stack.push_back({id, k});
                break;
            }
            out.parent[top.node] = stack.back().node;
        }
    }
    for (std::size_t i = stack.size(); i-- > 1;) out.parent[stack[i].node] = stack[i - 1].node;
    out.parent[stack[0].node] = stack[0].node;
    // Drop the padding in place (every row moves towards the front).
    for (std::uint32_t y = 0; y < height; ++y)
        std::copy_n(pixel_node.begin() + std::ptrdiff_t(std::size_t(y + 1) * pw + 1), width,
                    pixel_node.begin() + std::ptrdiff_t(std::size_t(y) * width));
    pixel_node.resize(std::size_t(width) * height);
    pixel_node.shrink_to_fit();
    return out;
}

}  // namespace

ComponentTree build_component_tree(const std::uint16_t* levels, std::uint32_t width, std::uint32_t height,
                                   int bit_depth, TreeKind kind, int connectivity) {
    const std::size_t n = std::size_t(width) * height;
    const int max_value = bit_depth == 8 ? 255 : 65535;
    ComponentTree result;
    if (n == 0) return result;

    // The flooding builds the tree of lower level sets of its key: the level itself for a
    // min-tree, its complement for a max-tree, so one engine serves both.
    const bool invert = kind == TreeKind::Max;

    if ((std::size_t(width) + 2) * (std::size_t(height) + 2) > kPixelMask)
        fail(kExitData, "image too large for the tree builder (at most 2^28 pixels)");
    std::vector<std::uint32_t> pixel_node;
    const Flooded flooded = connectivity == 4 ? flood<4>(levels, invert, width, height, max_value, pixel_node)
                                              : flood<8>(levels, invert, width, height, max_value, pixel_node);

    // Renumber by descending key (creation order among equals), so that every parent precedes
    // its children (a parent's key is strictly higher): ascending level for a max-tree.
    const std::uint32_t count = std::uint32_t(flooded.key.size());
    std::vector<std::uint32_t> rank(count);
    {
        std::vector<std::uint32_t> start(std::size_t(max_value) + 2, 0);
        for (auto k : flooded.key) ++start[std::size_t(max_value - k) + 1];
        for (int v = 0; v <= max_value; ++v) start[v + 1] += start[v];
        for (std::uint32_t i = 0; i < count; ++i) rank[i] = start[max_value - flooded.key[i]]++;
    }
    NodeArrays& t = result.nodes;
    t.parent.assign(count, 0);
    t.level.assign(count, 0);
    for (std::uint32_t i = 0; i < count; ++i) {
        const std::uint32_t r = rank[i];
        t.parent[r] = rank[flooded.parent[i]];
        t.level[r] = std::uint16_t(kind == TreeKind::Max ? max_value - flooded.key[i] : flooded.key[i]);
    }
    for (auto& node : pixel_node) node = rank[node];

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
            // Each 4-neighbour edge: +1 while the neighbour is outside the CCs holding p (higher
            // key, or off the image), -1 once it has joined them (lower key); equal keys share a
            // node and cancel out. Summed over a CC, this is its perimeter.
            const int k = levels[p];
            auto edge = [&](std::size_t q) {
                const int d = invert ? k - levels[q] : levels[q] - k;  // > 0: q has the higher key
                return d > 0 ? 1 : (d < 0 ? -1 : 0);
            };
            int delta = 0;
            delta += x == 0 ? 1 : edge(p - 1);
            delta += x + 1 == width ? 1 : edge(p + 1);
            delta += y == 0 ? 1 : edge(p - width);
            delta += y + 1 == height ? 1 : edge(p + width);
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

void quantize_tree_levels(ComponentTree& tree, const std::vector<std::uint16_t>& selected, TreeKind kind) {
    NodeArrays& t = tree.nodes;
    const std::size_t n = t.size();
    if (n == 0 || selected.empty()) return;
    // For a max-tree, map[l] = largest selected level <= l; for a min-tree the smallest >= l.
    std::vector<std::uint16_t> map(65536);
    std::vector<std::uint8_t> is_selected(65536, 0);
    for (auto l : selected) is_selected[l] = 1;
    if (kind == TreeKind::Max) {
        std::uint16_t current = selected.front();
        for (std::size_t l = 0; l < map.size(); ++l) {
            if (is_selected[l]) current = std::uint16_t(l);
            map[l] = current;
        }
    } else {
        std::uint16_t current = selected.back();
        for (std::size_t l = map.size(); l-- > 0;) {
            if (is_selected[l]) current = std::uint16_t(l);
            map[l] = current;
        }
    }
    std::vector<std::uint8_t> keep(n, 1);
    for (std::size_t i = 0; i < n; ++i) t.level[i] = map[t.level[i]];
    for (std::size_t i = 1; i < n; ++i) keep[i] = t.level[i] != t.level[t.parent[i]];
    simplify_tree(tree, keep);
}

std::vector<std::uint16_t> levels_from_pixel_map(const NodeArrays& nodes, const std::vector<std::uint32_t>& pixel_node) {
    std::vector<std::uint16_t> out(pixel_node.size());
    for (std::size_t p = 0; p < out.size(); ++p) out[p] = nodes.level[pixel_node[p]];
    return out;
}

}  // namespace spt

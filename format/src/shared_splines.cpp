#include "shared_splines.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

#include <xxhash.h>

namespace spt::detail {

std::vector<std::uint32_t> shared_spline_sources(const std::vector<std::uint32_t>& parent, const Splines& s,
                                                 std::span<const std::int32_t> q) {
    const std::size_t nodes = parent.size(), count = s.degree.size();
    std::vector<std::uint32_t> source(count, 0);
    const auto first_cp = [&](std::size_t i) { return s.spline_cp_offset[i]; };
    const auto cps = [&](std::size_t i) { return s.spline_cp_offset[i + 1] - s.spline_cp_offset[i]; };
    const auto hash = [&](std::size_t i) {
        return XXH3_64bits_withSeed(q.data() + 3 * std::size_t(first_cp(i)), 3 * std::size_t(cps(i)) * sizeof(std::int32_t),
                                    s.degree[i]);
    };
    const auto same = [&](std::size_t a, std::size_t b) {
        return s.degree[a] == s.degree[b] && cps(a) == cps(b) &&
               std::memcmp(q.data() + 3 * std::size_t(first_cp(a)), q.data() + 3 * std::size_t(first_cp(b)),
                           3 * std::size_t(cps(a)) * sizeof(std::int32_t)) == 0;
    };

    // Children grouped by parent (counting sort), so that each parent's table is built once.
    std::vector<std::uint32_t> child_start(nodes + 1, 0), children(nodes > 0 ? nodes - 1 : 0);
    for (std::size_t i = 1; i < nodes; ++i) ++child_start[parent[i] + 1];
    for (std::size_t p = 0; p < nodes; ++p) child_start[p + 1] += child_start[p];
    {
        std::vector<std::uint32_t> at(child_start.begin(), child_start.end() - 1);
        for (std::size_t i = 1; i < nodes; ++i) children[at[parent[i]]++] = static_cast<std::uint32_t>(i);
    }

    // Open addressing over a parent's splines: slot -> 1 + spline index (0 = empty).
    std::vector<std::uint64_t> slot_hash;
    std::vector<std::uint32_t> slot_spline;
    for (std::size_t p = 0; p < nodes; ++p) {
        const std::uint32_t first = s.node_spline_offset[p], last = s.node_spline_offset[p + 1];
        if (first == last || child_start[p] == child_start[p + 1]) continue;
        const std::size_t size = std::bit_ceil(2 * std::size_t(last - first));
        slot_hash.assign(size, 0);
        slot_spline.assign(size, 0);
        for (std::uint32_t i = first; i < last; ++i) {
            const std::uint64_t h = hash(i);
            std::size_t k = h & (size - 1);
            bool known = false;  // an earlier copy of the same spline in p: the first one is named
            for (; slot_spline[k] != 0; k = (k + 1) & (size - 1))
                if (slot_hash[k] == h && same(slot_spline[k] - 1, i)) {
                    known = true;
                    break;
                }
            if (!known) {
                slot_hash[k] = h;
                slot_spline[k] = i + 1;
            }
        }
        for (std::uint32_t c = child_start[p]; c < child_start[p + 1]; ++c) {
            const std::uint32_t node = children[c];
            for (std::uint32_t i = s.node_spline_offset[node]; i < s.node_spline_offset[node + 1]; ++i) {
                const std::uint64_t h = hash(i);
                for (std::size_t k = h & (size - 1); slot_spline[k] != 0; k = (k + 1) & (size - 1))
                    if (slot_hash[k] == h && same(slot_spline[k] - 1, i)) {
                        source[i] = slot_spline[k] - first;  // 1 + index within the parent
                        break;
                    }
            }
        }
    }
    return source;
}

}  // namespace spt::detail

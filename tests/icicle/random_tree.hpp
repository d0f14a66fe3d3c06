// A random tree channel for the icicle tests and tools/bench/icicle_bench: n nodes, each parent
// among the previous 200 nodes, levels rising by 1 to 3 per step (a 16-bit scale for large n),
// areas summed up the tree, children in CSR order. Same seed, same tree.
#pragma once

#include <cstdint>
#include <random>

#include "spt/document.hpp"

namespace spt::test {

inline Channel random_tree(std::uint32_t n, std::uint32_t seed = 7) {
    Channel c;
    c.name = "gray";
    std::mt19937 rng(seed);
    c.tree.parent.assign(n, 0);
    c.tree.level.assign(n, 0);
    c.tree.area.assign(n, 1);
    c.tree.perimeter.assign(n, 4);
    for (std::uint32_t v = 1; v < n; ++v) {
        c.tree.parent[v] = std::uniform_int_distribution<std::uint32_t>(v > 200 ? v - 200 : 0, v - 1)(rng);
        c.tree.level[v] = static_cast<std::uint16_t>(c.tree.level[c.tree.parent[v]] + 1 + rng() % 3);
    }
    for (std::uint32_t v = n; v-- > 1;) c.tree.area[c.tree.parent[v]] += c.tree.area[v];
    build_children(c.tree);
    return c;
}

}  // namespace spt::test

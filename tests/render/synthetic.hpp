// Synthetic spline channels for the render tests and the throughput benchmark.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "spt/document.hpp"

namespace spt::test {

struct Cp {
    float x, y, r;
};

// Appends one spline to the node currently being built (the last node_spline_offset entry).
inline void add_spline(Splines& sp, int degree, const std::vector<Cp>& cps) {
    sp.degree.push_back(static_cast<std::uint8_t>(degree));
    if (sp.spline_cp_offset.empty()) sp.spline_cp_offset.push_back(0);
    for (const Cp& c : cps) {
        sp.x.push_back(c.x);
        sp.y.push_back(c.y);
        sp.r.push_back(c.r);
    }
    sp.spline_cp_offset.push_back(static_cast<std::uint32_t>(sp.x.size()));
    sp.node_spline_offset.back() = static_cast<std::uint32_t>(sp.degree.size());
}

inline void begin_node(Splines& sp) {
    if (sp.node_spline_offset.empty()) sp.node_spline_offset.push_back(0);
    sp.node_spline_offset.push_back(sp.node_spline_offset.back());
}

// A random spline of `degree` around (cx, cy): n control points wandering by `step`.
inline std::vector<Cp> random_cps(std::mt19937& rng, int degree, float cx, float cy, float step, float rmin,
                                  float rmax, int extra = -1) {
    std::uniform_real_distribution<float> u(-1.f, 1.f), ur(rmin, rmax);
    std::uniform_int_distribution<int> ne(0, 4);
    const int n = degree + 1 + (extra >= 0 ? extra : ne(rng));
    std::vector<Cp> cps;
    float x = cx, y = cy;
    for (int i = 0; i < n; ++i) {
        cps.push_back({x, y, ur(rng)});
        x += step * u(rng);
        y += step * u(rng);
    }
    return cps;
}

// A channel of `nodes` nodes over w x h: node 0 is the root without splines; levels follow
// a random tree (children above their parent for Max, below for Min). A `large` fraction of
// nodes are big (long, thick splines), the rest small blobs, like a natural image's tree.
inline Channel random_channel(std::uint32_t seed, std::size_t nodes, int w, int h, TreeKind kind,
                              double large_fraction = 0.002) {
    std::mt19937 rng(seed);
    Channel ch;
    ch.name = "gray";
    ch.kind = kind;
    ch.has_splines = true;
    auto& t = ch.tree;
    std::uniform_real_distribution<float> ux(0.f, static_cast<float>(w)), uy(0.f, static_cast<float>(h));
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::uniform_int_distribution<int> udeg(0, 3), ustep(1, 6);
    for (std::size_t n = 0; n < nodes; ++n) {
        const std::uint32_t parent = n == 0 ? 0 : static_cast<std::uint32_t>(rng() % n);
        t.parent.push_back(parent);
        int level = 128;
        if (n > 0) {
            const int base = t.level[parent];
            level = kind == TreeKind::Max ? std::min(255, base + ustep(rng)) : std::max(0, base - ustep(rng));
        }
        t.level.push_back(static_cast<std::uint16_t>(level));
        begin_node(ch.splines);
        if (n == 0) continue;
        const bool large = u01(rng) < large_fraction || n < 4;
        const int nspl = large ? 3 : 1 + static_cast<int>(rng() % 2);
        // The splines of one node are branches of one skeleton: they start near each other.
        const float cx = ux(rng), cy = uy(rng);
        std::uniform_real_distribution<float> near(large ? -60.f : -4.f, large ? 60.f : 4.f);
        for (int s = 0; s < nspl; ++s) {
            const int d = udeg(rng);
            const float sx = cx + near(rng), sy = cy + near(rng);
            if (large)
                add_spline(ch.splines, d, random_cps(rng, d, sx, sy, 120.f, 8.f, 40.f));
            else
                add_spline(ch.splines, d, random_cps(rng, d, sx, sy, 3.f, 0.f, 2.5f));
        }
    }
    build_children(t);
    return ch;
}

}  // namespace spt::test

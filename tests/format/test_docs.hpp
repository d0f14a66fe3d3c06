// Documents with every field filled, shared by the container tests and the golden-file
// generator (the golden files in tests/golden/ are these documents: v1.0-* written by format
// 1.0, v1.1-* by format 1.1).
#pragma once

#include <gtest/gtest.h>

#include <array>

#include "spt/document.hpp"

namespace spt::test {

// Channel with 5 nodes on a 6x4 image:  0 (root) -> 1 -> 3, 0 -> 2 -> 4.
inline Channel make_channel(const std::string& name, TreeKind kind, std::uint8_t conn, bool pixel_map,
                            bool skeletons, bool splines, float grid) {
    Channel ch;
    ch.name = name;
    ch.kind = kind;
    ch.connectivity = conn;
    NodeArrays& t = ch.tree;
    t.parent = {0, 0, 0, 1, 2};
    t.level = {10, 40, 80, 200, 255};
    t.area = {24, 9, 6, 2, 1};
    t.x0 = {0, 0, 3, 1, 4};
    t.y0 = {0, 0, 1, 1, 2};
    t.x1 = {6, 3, 6, 2, 5};
    t.y1 = {4, 3, 3, 3, 3};
    t.perimeter = {20, 12, 10, 6, 4};
    t.depth = {0, 1, 1, 2, 2};
    build_children(t);
    if (pixel_map) ch.pixel_node = {1, 1, 1, 0, 0, 0,  //
                                    1, 3, 1, 2, 2, 2,  //
                                    1, 3, 1, 2, 4, 2,  //
                                    0, 0, 0, 0, 0, 0};
    ch.removed = {0, 0, 1, 0, 1};
    ch.has_skeletons = skeletons;
    if (skeletons) {
        Skeletons& s = ch.skeletons;
        s.node_branch_offset = {0, 1, 3, 3, 4, 4};
        s.branch_point_offset = {0, 3, 5, 6, 8};
        s.x = {0.5f, 2.5f, 5.f, 1.f, 1.f, 4.f, 1.f, 1.f};
        s.y = {0.f, 1.5f, 3.f, 1.f, 2.f, 1.5f, 1.f, 2.f};
        s.r = {3.f, 2.5f, 2.f, 1.4142135f, 1.f, 1.f, 0.5f, 0.5f};
    }
    ch.has_splines = splines;
    if (splines) {
        Splines& s = ch.splines;
        s.node_spline_offset = {0, 1, 2, 4, 5, 5};
        s.degree = {3, 1, 2, 0, 1};
        s.spline_cp_offset = {0, 4, 6, 9, 10, 12};
        // Values on the `grid` (multiples of it) so that packed documents round-trip exactly.
        const float v[12][3] = {{0, 0, 3},  {8, 4, 20}, {16, 12, 18}, {40, 24, 16}, {8, 8, 11}, {8, 16, 8},
                                {24, 8, 8}, {32, 12, 8}, {40, 16, 7}, {36, 16, 4},  {8, 8, 4},  {-8, 40, 2}};
        for (const auto& p : v) {
            s.x.push_back(p[0] * grid);
            s.y.push_back(p[1] * grid);
            s.r.push_back(p[2] * grid);
        }
    }
    return ch;
}

inline Document make_full_document() {
    Document d;
    d.width = 6;
    d.height = 4;
    d.bit_depth = 8;
    d.color_model = "ycbcr";
    d.meta = {{"tree", {{"area_filter", 0.001}, {"layers", 12}}},
              {"input", {{"file", "t.png"}, {"xxh64", "0123456789abcdef"}}},
              {"tool", "splinetree 0.1.0"},
              {"list", {1, 2.5, "three", nullptr, true}}};
    d.channels.push_back(make_channel("Y", TreeKind::Max, 8, true, true, true, 0.1f));
    d.channels.push_back(make_channel("Cb", TreeKind::Min, 4, false, false, true, 0.3f));
    d.channels.push_back(make_channel("Cr", TreeKind::Max, 8, true, true, false, 1.f));
    d.edits = {R"({"ops":[{"op":"remove","nodes":[2]}]})", R"({"ops":[{"op":"translate","dx":1}]})"};
    d.lossless = true;
    d.quant_step = 0.25;
    return d;
}

inline Document make_packed_document() {
    Document d;
    d.width = 6;
    d.height = 4;
    d.bit_depth = 16;
    d.color_model = "gray";
    d.meta = {{"pack", {{"quant_step", 0.125}}}};
    Channel ch = make_channel("gray", TreeKind::Max, 8, false, false, true, 0.125f);
    for (auto& l : ch.tree.level) l = static_cast<std::uint16_t>(l * 257);
    d.channels.push_back(std::move(ch));
    d.packed = true;
    d.lossless = false;
    d.quant_step = 0.125;
    return d;
}

// A packed document whose nodes hold copies of their parents' splines (format 1.1 stores them
// as references). Tree as make_channel: 0 -> 1 -> 3, 0 -> 2 -> 4. Splines, in node order:
//   node 0: A, B      node 1: A, C, D      node 2: B, B      node 3: C, A, E      node 4: A
// D has B's control points but degree 1 (not a copy); node 4's A is its grandparent's only.
inline constexpr std::uint32_t kSharedSources[] = {0, 0, 1, 0, 0, 2, 2, 2, 1, 0, 0};
inline Document make_shared_document() {
    Document d;
    d.width = 6;
    d.height = 4;
    d.color_model = "gray";
    d.meta = {{"pack", {{"quant_step", 0.125}}}};
    Channel ch = make_channel("gray", TreeKind::Max, 8, false, false, false, 1.f);
    using Points = std::vector<std::array<float, 3>>;
    const Points a = {{0, 0, 3}, {8, 4, 20}}, b = {{16, 12, 18}, {40, 24, 16}, {8, 8, 11}},
                 c = {{8, 16, 8}, {24, 8, 8}, {32, 12, 8}, {40, 16, 7}}, e = {{36, 16, 4}, {-8, 40, 2}};
    const std::vector<std::vector<std::pair<int, const Points*>>> nodes = {
        {{1, &a}, {2, &b}}, {{1, &a}, {3, &c}, {1, &b}}, {{2, &b}, {2, &b}}, {{3, &c}, {1, &a}, {1, &e}}, {{1, &a}}};
    Splines& s = ch.splines;
    s.node_spline_offset = {0};
    s.spline_cp_offset = {0};
    for (const auto& splines : nodes) {
        for (const auto& [degree, points] : splines) {
            s.degree.push_back(static_cast<std::uint8_t>(degree));
            for (const auto& p : *points) {
                s.x.push_back(p[0] * 0.125f);
                s.y.push_back(p[1] * 0.125f);
                s.r.push_back(p[2] * 0.125f);
            }
            s.spline_cp_offset.push_back(static_cast<std::uint32_t>(s.x.size()));
        }
        s.node_spline_offset.push_back(static_cast<std::uint32_t>(s.degree.size()));
    }
    ch.has_splines = true;
    d.channels.push_back(std::move(ch));
    d.packed = true;
    d.quant_step = 0.125;
    return d;
}

inline Document make_minimal_document() {
    Document d;
    d.width = 1;
    d.height = 1;
    Channel ch;
    ch.name = "gray";
    ch.tree.parent = {0};
    ch.tree.level = {7};
    ch.tree.area = {1};
    ch.tree.x0 = {0};
    ch.tree.y0 = {0};
    ch.tree.x1 = {1};
    ch.tree.y1 = {1};
    ch.tree.perimeter = {4};
    ch.tree.depth = {0};
    build_children(ch.tree);
    d.channels.push_back(std::move(ch));
    return d;
}

inline void expect_same(const Document& a, const Document& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.bit_depth, b.bit_depth);
    EXPECT_EQ(a.color_model, b.color_model);
    EXPECT_EQ(a.meta, b.meta);
    EXPECT_EQ(a.edits, b.edits);
    EXPECT_EQ(a.packed, b.packed);
    EXPECT_EQ(a.lossless, b.lossless);
    EXPECT_EQ(a.quant_step, b.quant_step);
    ASSERT_EQ(a.channels.size(), b.channels.size());
    for (std::size_t c = 0; c < a.channels.size(); ++c) {
        SCOPED_TRACE("channel " + std::to_string(c));
        const Channel &x = a.channels[c], &y = b.channels[c];
        EXPECT_EQ(x.name, y.name);
        EXPECT_EQ(x.kind, y.kind);
        EXPECT_EQ(x.connectivity, y.connectivity);
        EXPECT_EQ(x.tree.parent, y.tree.parent);
        EXPECT_EQ(x.tree.level, y.tree.level);
        EXPECT_EQ(x.tree.area, y.tree.area);
        EXPECT_EQ(x.tree.x0, y.tree.x0);
        EXPECT_EQ(x.tree.y0, y.tree.y0);
        EXPECT_EQ(x.tree.x1, y.tree.x1);
        EXPECT_EQ(x.tree.y1, y.tree.y1);
        EXPECT_EQ(x.tree.perimeter, y.tree.perimeter);
        EXPECT_EQ(x.tree.depth, y.tree.depth);
        EXPECT_EQ(x.tree.child_offset, y.tree.child_offset);
        EXPECT_EQ(x.tree.children, y.tree.children);
        EXPECT_EQ(x.pixel_node, y.pixel_node);
        EXPECT_EQ(x.removed, y.removed);
        EXPECT_EQ(x.has_skeletons, y.has_skeletons);
        if (x.has_skeletons && y.has_skeletons) {
            EXPECT_EQ(x.skeletons.node_branch_offset, y.skeletons.node_branch_offset);
            EXPECT_EQ(x.skeletons.branch_point_offset, y.skeletons.branch_point_offset);
            EXPECT_EQ(x.skeletons.x, y.skeletons.x);
            EXPECT_EQ(x.skeletons.y, y.skeletons.y);
            EXPECT_EQ(x.skeletons.r, y.skeletons.r);
        }
        EXPECT_EQ(x.has_splines, y.has_splines);
        if (x.has_splines && y.has_splines) {
            EXPECT_EQ(x.splines.node_spline_offset, y.splines.node_spline_offset);
            EXPECT_EQ(x.splines.degree, y.splines.degree);
            EXPECT_EQ(x.splines.spline_cp_offset, y.splines.spline_cp_offset);
            EXPECT_EQ(x.splines.x, y.splines.x);
            EXPECT_EQ(x.splines.y, y.splines.y);
            EXPECT_EQ(x.splines.r, y.splines.r);
        }
    }
}

}  // namespace spt::test

// Icicle layout invariants on the development images, item coverage (narrow nodes merged, never
// dropped), cushion and colour map, removed/selected drawing, locate against the pixel map.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>

#include "spt/component_tree.hpp"
#include "spt/errors.hpp"
#include "spt/icicle.hpp"
#include "spt/image_io.hpp"
#include "random_tree.hpp"

#ifndef SKIMAGE_DATA
#define SKIMAGE_DATA "/usr/lib/python3/dist-packages/skimage/data"
#endif

namespace {

using namespace spt;

struct Case {
    std::string image;
    TreeKind kind;
    int connectivity;
};

void PrintTo(const Case& c, std::ostream* os) {
    *os << c.image << (c.kind == TreeKind::Max ? " max-tree " : " min-tree ") << c.connectivity << "-connected";
}

Channel channel_of(const std::string& image, TreeKind kind, int connectivity) {
    ImageReadOptions ro;
    ro.to_gray = true;
    const PlaneImage img = read_image(std::string(SKIMAGE_DATA) + "/" + image, ro);
    ComponentTree t = build_component_tree(img.planes[0].data(), img.width, img.height, img.bit_depth, kind, connectivity);
    Channel c;
    c.name = "gray";
    c.kind = kind;
    c.connectivity = std::uint8_t(connectivity);
    c.tree = std::move(t.nodes);
    c.pixel_node = std::move(t.pixel_node);
    return c;
}

// Every invariant of the issue, on the exact layout and on the pixel rectangles.
void check_layout(const Channel& c, const IcicleLayout& L, const std::string& what) {
    const NodeArrays& t = c.tree;
    const double W = L.width, eps = 1e-6;
    const std::uint32_t top = L.top;
    EXPECT_EQ(L.x0[top], 0.0) << what;
    EXPECT_EQ(L.x1[top], W) << what;
    EXPECT_EQ(L.y0[top], 0.0) << what;
    EXPECT_EQ(L.y1[top], L.root_band) << what;
    const double scale = W / double(t.area[top]);
    std::size_t checked = 0;
    for (std::size_t p = 0; p < t.size(); ++p) {
        if (!L.in_plot[p]) continue;
        double sum = 0, cursor = L.x0[p];
        for (std::uint32_t k = L.order_offset[p]; k < L.order_offset[p + 1]; ++k) {
            const std::uint32_t ch = L.order[k];
            ASSERT_EQ(t.parent[ch], p);
            // Inside the parent's x-range, left to right without overlap.
            ASSERT_GE(L.x0[ch], L.x0[p] - eps) << what << " node " << ch;
            ASSERT_LE(L.x1[ch], L.x1[p] + eps) << what << " node " << ch;
            ASSERT_GE(L.x0[ch], cursor - eps) << what << " node " << ch;
            cursor = L.x1[ch];
            // Width proportional to area, exactly and to a pixel after rounding.
            const double w = L.x1[ch] - L.x0[ch];
            ASSERT_NEAR(w, scale * double(t.area[ch]), eps) << what << " node " << ch;
            const int pw = icicle_px(L.x1[ch]) - icicle_px(L.x0[ch]);
            ASSERT_LT(std::abs(pw - w), 1.0 + eps) << what << " node " << ch;
            sum += w;
            // From the parent's level to its own.
            ASSERT_EQ(L.y0[ch], L.y_of_level(t.level[p])) << what << " node " << ch;
            ASSERT_EQ(L.y0[ch], L.y1[p]) << what << " node " << ch;
            ASSERT_EQ(L.y1[ch], L.y_of_level(t.level[ch])) << what << " node " << ch;
            ASSERT_GT(L.y1[ch], L.y0[ch]) << what << " node " << ch;
            ++checked;
        }
        ASSERT_LE(sum, L.x1[p] - L.x0[p] + eps) << what << " children of " << p;
    }
    // Levels map linearly onto the axis: top level at the band, the extreme at the bottom.
    EXPECT_EQ(L.y_of_level(L.level_top), L.root_band);
    if (L.level_extreme != L.level_top) {
        EXPECT_DOUBLE_EQ(L.y_of_level(L.level_extreme), L.height);
    }
    std::size_t in_plot = 0;
    for (auto v : L.in_plot) in_plot += v;
    EXPECT_EQ(checked + 1, in_plot) << what;
}

// Items never overlap, stay in the plot, and account for every node of the plot.
void check_items(const Channel& c, const IcicleLayout& L, const IcicleItems& it, const std::string& what) {
    const NodeArrays& t = c.tree;
    const int W = int(L.width), H = int(L.height);
    std::vector<std::uint8_t> painted(std::size_t(W) * H, 0);
    std::vector<std::uint8_t> covered(t.size(), 0);
    for (std::size_t k = 0; k < it.size(); ++k) {
        ASSERT_GE(it.x0[k], 0);
        ASSERT_GE(it.y0[k], 0);
        ASSERT_LE(it.x1[k], W);
        ASSERT_LE(it.y1[k], H);
        for (int y = it.y0[k]; y < it.y1[k]; ++y)
            for (int x = it.x0[k]; x < it.x1[k]; ++x) {
                ASSERT_EQ(painted[std::size_t(y) * W + x], 0) << what << ": items overlap at " << x << "," << y;
                painted[std::size_t(y) * W + x] = 1;
            }
        for (std::uint32_t j = it.member_offset[k]; j < it.member_offset[k + 1]; ++j) covered[it.members[j]] = 1;
        if (!it.merged[k]) {
            EXPECT_EQ(it.member_offset[k + 1] - it.member_offset[k], 1u);
            const std::uint32_t v = it.node[k];
            EXPECT_EQ(it.x0[k], icicle_px(L.x0[v]));
            EXPECT_EQ(it.x1[k], icicle_px(L.x1[v]));
        }
    }
    // Every node is drawn, a member of a drawn or folded merged run, or below one: never dropped.
    std::vector<std::uint8_t> rep(t.size(), 0);
    for (std::size_t k = 0; k < it.size(); ++k)
        for (std::uint32_t j = it.member_offset[k]; j < it.member_offset[k + 1]; ++j) rep[it.members[j]] = it.merged[k] ? 2 : 1;
    std::size_t folded = 0;
    for (std::size_t j = 0; j < it.fold_node.size(); ++j) {
        ASSERT_LT(it.fold_item[j], it.size());
        ASSERT_EQ(rep[it.fold_node[j]], 0);
        rep[it.fold_node[j]] = 2;
        ++folded;
    }
    std::size_t lost = 0, in_plot = 0;
    for (std::size_t v = 0; v < t.size(); ++v) {
        if (!L.in_plot[v]) continue;
        ++in_plot;
        if (rep[v] == 0 && v != L.top && rep[t.parent[v]] == 2) rep[v] = 2;
        if (rep[v] == 0) {
            ASSERT_NE(v, L.top);
            ADD_FAILURE() << what << ": node " << v << " neither drawn nor merged";
            ++lost;
            break;
        }
    }
    std::cout << what << ": " << in_plot << " nodes, " << it.size() << " items, " << folded << " run members folded\n";
    EXPECT_EQ(lost, 0u) << what;
}

class DevImages : public ::testing::TestWithParam<Case> {};

TEST_P(DevImages, LayoutInvariantsAndItemCoverage) {
    const Case& cs = GetParam();
    const Channel c = channel_of(cs.image, cs.kind, cs.connectivity);
    const std::string what = cs.image + (cs.kind == TreeKind::Max ? " max" : " min") + std::to_string(cs.connectivity);
    for (double w : {950.0, 333.0}) {
        const IcicleLayout L = layout_icicle(c.tree, c.kind, 0, w, 550, 14);
        check_layout(c, L, what + " width " + std::to_string(int(w)));
        const IcicleItems it = icicle_items(L, c.tree, 1.0);
        check_items(c, L, it, what);
    }
    // Zoom into the child with the most descendants' area beyond the root's first level.
    std::uint32_t zoom = c.tree.size() > 1 ? 1 : 0;
    for (std::uint32_t v = 1; v < c.tree.size(); ++v)
        if (c.tree.depth[v] == 3 && c.tree.area[v] > c.tree.area[zoom] / 4) {
            zoom = v;
            break;
        }
    const IcicleLayout Z = layout_icicle(c.tree, c.kind, zoom, 700, 400, 8);
    check_layout(c, Z, what + " zoom " + std::to_string(zoom));
    check_items(c, Z, icicle_items(Z, c.tree, 1.0), what + " zoom");
    for (std::size_t v = 0; v < c.tree.size(); ++v) {
        bool below = v == zoom;
        for (std::uint32_t a = std::uint32_t(v); !below && a != 0;) below = (a = c.tree.parent[a]) == zoom;
        ASSERT_EQ(Z.in_plot[v] != 0, below) << v;
        if (v > 64) break;  // the ancestor walk is O(depth); a prefix suffices
    }
}

INSTANTIATE_TEST_SUITE_P(Icicle, DevImages,
                         ::testing::Values(Case{"camera.png", TreeKind::Max, 8}, Case{"camera.png", TreeKind::Max, 4},
                                           Case{"camera.png", TreeKind::Min, 8}, Case{"coins.png", TreeKind::Max, 8},
                                           Case{"coins.png", TreeKind::Min, 4}, Case{"moon.png", TreeKind::Max, 8},
                                           Case{"page.png", TreeKind::Min, 8}, Case{"astronaut.png", TreeKind::Max, 8},
                                           Case{"horse.png", TreeKind::Max, 8}, Case{"text.png", TreeKind::Min, 8}),
                         [](const auto& info) {
                             std::string n = info.param.image.substr(0, info.param.image.find('.'));
                             return n + (info.param.kind == TreeKind::Max ? "_max" : "_min") +
                                    std::to_string(info.param.connectivity);
                         });

TEST(Icicle, CushionProfile) {
    EXPECT_DOUBLE_EQ(cushion_profile(0.0), 0.9);
    EXPECT_DOUBLE_EQ(cushion_profile(1.0), 0.45);
    // Bernstein form of [0.9, 0.9, 0.9, 0.45]: 0.9 - 0.45 t^3.
    for (double t = 0; t <= 1.0; t += 0.0625) {
        EXPECT_NEAR(cushion_profile(t), 0.9 - 0.45 * t * t * t, 1e-12);
        EXPECT_LE(cushion_profile(t + 0.0625), cushion_profile(t) + 1e-12);
    }
}

// CIELAB L* of an sRGB colour.
double lightness(Rgb c) {
    auto lin = [](double v) {
        v /= 255.0;
        return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
    };
    const double Y = 0.2126 * lin(c.r) + 0.7152 * lin(c.g) + 0.0722 * lin(c.b);
    return Y > 0.008856 ? 116.0 * std::cbrt(Y) - 16.0 : 903.3 * Y;
}

TEST(Icicle, ColormapIsIsoLuminant) {
    for (int k = 0; k <= 255; ++k) EXPECT_NEAR(lightness(icicle_colormap(k / 255.0)), 70.0, 0.8) << k;
    const Rgb a = icicle_colormap(0.0), b = icicle_colormap(1.0);
    EXPECT_GT(a.b, a.r);  // blue end
    EXPECT_GT(b.r, b.b);  // orange end
}

Channel figure_like() {
    // Root (area 100, level 10) with children 1 (60, level 50) and 2 (30, level 80); 3 under 1 (20, 90).
    Channel c;
    c.name = "gray";
    c.tree.parent = {0, 0, 0, 1};
    c.tree.level = {10, 50, 80, 90};
    c.tree.area = {100, 60, 30, 20};
    c.tree.x0 = {0, 0, 50, 5};
    c.tree.y0 = {0, 0, 0, 0};
    c.tree.perimeter = {40, 30, 20, 18};
    c.tree.depth = {0, 1, 1, 2};
    build_children(c.tree);
    return c;
}

TEST(Icicle, RasterCushionRemovedAndSelected) {
    Channel c = figure_like();
    IcicleOptions o;
    o.width = 400;
    o.height = 300;
    o.selected = {3};
    IcicleScene s = build_icicle_scene(c, o);
    ASSERT_EQ(s.items.size(), 4u);
    std::vector<std::uint8_t> rgb = rasterize_icicle(s, c);
    auto at = [&](int x, int y) { return &rgb[(std::size_t(y) * s.width + x) * 3]; };
    // Node 2: top-left brighter than bottom-right, the HSV value follows the cushion exactly.
    std::size_t k2 = 0;
    while (s.items.node[k2] != 2) ++k2;
    const int x0 = s.plot_x + s.items.x0[k2], x1 = s.plot_x + s.items.x1[k2] - 1;
    const int y0 = s.plot_y + s.items.y0[k2], y1 = s.plot_y + s.items.y1[k2] - 1;
    const auto vmax = [](const std::uint8_t* p) { return std::max({p[0], p[1], p[2]}); };
    EXPECT_GT(vmax(at(x0, y0)), vmax(at(x1, y1)));
    const int w = x1 - x0 + 1, h = y1 - y0 + 1;
    EXPECT_NEAR(vmax(at(x0, y0)), 255.0 * cushion_profile(0.5 / w) * cushion_profile(0.5 / h), 0.51);
    EXPECT_NEAR(vmax(at(x1, y1)), 255.0 * cushion_profile(1 - 0.5 / w) * cushion_profile(1 - 0.5 / h), 0.51);
    // Selected node 3 outlined in red.
    std::size_t k3 = 0;
    while (s.items.node[k3] != 3) ++k3;
    const std::uint8_t* corner = at(s.plot_x + s.items.x0[k3], s.plot_y + s.items.y0[k3]);
    EXPECT_EQ(corner[0], 255);
    EXPECT_EQ(corner[1], 0);
    EXPECT_EQ(corner[2], 0);
    // Removed node 2: translucent over white (lighter), and opacity in the SVG.
    c.removed = {0, 0, 1, 0};
    s = build_icicle_scene(c, o);
    const std::vector<std::uint8_t> faded = rasterize_icicle(s, c);
    const std::uint8_t* f = &faded[(std::size_t(y1) * s.width + x1) * 3];
    const std::uint8_t* n = at(x1, y1);
    for (int k = 0; k < 3; ++k) {
        EXPECT_GT(f[k], n[k]);
        EXPECT_NEAR(f[k], 255 * 0.65 + 0.35 * n[k], 1.0);
    }
    const std::string svg = icicle_svg_document(s, c);
    EXPECT_NE(svg.find("data-node=\"2\" data-parent=\"0\" data-level=\"80\" data-area=\"30\" opacity=\"0.35\""), std::string::npos);
    EXPECT_NE(svg.find("<title>node 3&#10;parent 1&#10;level 90 (from 50)&#10;area 20"), std::string::npos);
    // Deterministic.
    EXPECT_EQ(faded, rasterize_icicle(build_icicle_scene(c, o), c));
    EXPECT_EQ(svg, icicle_svg_document(build_icicle_scene(c, o), c));
}

// A malformed tree whose children outgrow their parent (areas as a damaged container may hold
// them) lays items out past the panel: drawing clips them instead of writing out of bounds.
TEST(Icicle, ChildrenLargerThanTheirParentStayInThePicture) {
    // Past int (4e18 / 100 * 400 px) and within it (2e8 / 100 * 400 = 8e8 px: a bar that wide
    // sized buffers of 6 GB).
    for (const std::uint64_t big : {4000000000000000000ull, 200000000ull}) {
        Channel c = figure_like();
        c.tree.area = {100, 60, big, 20};
        IcicleOptions o;
        o.width = 400;
        o.height = 300;
        const IcicleScene s = build_icicle_scene(c, o);
        // Bars stay inside their parent's, so within the plot: the raster's per-bar buffers were
        // sized by the claimed area (GBs).
        for (std::size_t k = 0; k < s.items.size(); ++k) EXPECT_LE(s.items.x1[k], icicle_px(s.layout.width)) << k;
        const std::vector<std::uint8_t> rgb = rasterize_icicle(s, c);
        EXPECT_EQ(rgb.size(), std::size_t(s.width) * s.height * 3);
        // The panel's right margin stays white: nothing was drawn past the plot.
        for (int y = s.plot_y; y < s.plot_y + s.plot_h; ++y)
            for (int x = s.plot_x + s.plot_w; x < s.width; ++x)
                EXPECT_EQ(rgb[(std::size_t(y) * s.width + x) * 3], 255) << x << "," << y;
    }
}

TEST(Icicle, NarrowSiblingsMergeNeverDrop) {
    // A root with 2000 one-pixel children and one big child: at 500 px the small ones are narrow.
    Channel c;
    c.name = "gray";
    const std::uint32_t n = 2002;
    c.tree.parent.assign(n, 0);
    c.tree.level.assign(n, 100);
    c.tree.area.assign(n, 1);
    c.tree.level[0] = 0;
    c.tree.area[0] = 20000;
    c.tree.area[1] = 15000;
    c.tree.level[1] = 50;
    c.tree.perimeter.assign(n, 4);
    c.tree.level[700] = 200;  // one deeper leaf among the narrow ones
    build_children(c.tree);
    IcicleOptions o;
    o.width = 564;
    o.height = 300;
    o.color_by = ColorBy::Level;
    const IcicleScene s = build_icicle_scene(c, o);
    ASSERT_EQ(s.items.size(), 3u);  // root, node 1, one merged run
    std::size_t k = 0;
    while (!s.items.merged[k]) ++k;
    EXPECT_EQ(s.items.merged_total[k], 2000u);
    EXPECT_EQ(s.items.member_offset[k + 1] - s.items.member_offset[k], 2000u);
    EXPECT_EQ(s.items.y1[k], int(s.layout.height));  // down to the deepest member (level 200)
    const std::string svg = icicle_svg_body(s, c);
    EXPECT_NE(svg.find("merged: 2000 nodes"), std::string::npos);
    EXPECT_NE(svg.find(" 700 "), std::string::npos);
}

TEST(Icicle, FiftyThousandNodes) {
    // A random tree of 50,000 nodes (structure only; the timing is tools/bench/icicle_bench).
    const Channel c = test::random_tree(50000);
    for (std::uint32_t v = 1; v < c.tree.size(); ++v) ASSERT_GT(c.tree.level[v], c.tree.level[c.tree.parent[v]]);
    IcicleOptions o;
    o.bit_depth = 16;
    const IcicleScene s = build_icicle_scene(c, o);
    check_layout(c, s.layout, "random 50k");
    check_items(c, s.layout, s.items, "random 50k");
    EXPECT_EQ(rasterize_icicle(s, c).size(), std::size_t(o.width) * o.height * 3);
}

TEST(Icicle, LocateAgreesWithThePixelMap) {
    for (const char* image : {"camera.png", "coins.png"}) {
        const Channel c = channel_of(image, TreeKind::Max, 8);
        ImageReadOptions ro;
        ro.to_gray = true;
        const PlaneImage img = read_image(std::string(SKIMAGE_DATA) + "/" + image, ro);
        std::mt19937 rng(11);
        for (int trial = 0; trial < 500; ++trial) {
            const std::uint32_t x = rng() % img.width, y = rng() % img.height;
            const auto chain = locate_from_pixel_map(c, img.width, img.height, x, y);
            ASSERT_FALSE(chain.empty());
            EXPECT_EQ(chain.front(), c.pixel_node[std::size_t(y) * img.width + x]);
            EXPECT_EQ(c.tree.level[chain.front()], img.planes[0][std::size_t(y) * img.width + x]);
            EXPECT_EQ(chain.back(), 0u);
            for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
                EXPECT_EQ(c.tree.parent[chain[k]], chain[k + 1]);
                EXPECT_GT(c.tree.level[chain[k]], c.tree.level[chain[k + 1]]);
                EXPECT_LT(c.tree.area[chain[k]], c.tree.area[chain[k + 1]]);
                // The pixel lies in every node's bbox.
                EXPECT_TRUE(x >= c.tree.x0[chain[k]] && x < c.tree.x1[chain[k]] && y >= c.tree.y0[chain[k]] &&
                            y < c.tree.y1[chain[k]]);
            }
        }
        EXPECT_THROW(locate_from_pixel_map(c, img.width, img.height, img.width, 0), Error);
    }
}

TEST(Icicle, NodeListsAndOptions) {
    EXPECT_EQ(parse_node_list("3,1,5-7,3", 10), (std::vector<std::uint32_t>{1, 3, 5, 6, 7}));
    for (const char* bad : {"10", "a", "3-1", "-2", "1,,2", "2-x", "+1"}) {
        try {
            parse_node_list(bad, 10);
            ADD_FAILURE() << bad;
        } catch (const Error& e) {
            EXPECT_EQ(e.exit_code, kExitUsage) << bad;
        }
    }
    EXPECT_THROW(parse_color_by("hue"), Error);
    const Channel c = figure_like();
    EXPECT_THROW(node_attribute(c, ColorBy::SkeletonPoints), Error);
    EXPECT_THROW(node_attribute(c, ColorBy::ControlPoints), Error);
    IcicleOptions o;
    o.zoom = 9;
    EXPECT_THROW(build_icicle_scene(c, o), Error);
    o.zoom = 0;
    o.width = 10;
    EXPECT_THROW(build_icicle_scene(c, o), Error);
    EXPECT_EQ(base64_encode(std::vector<std::uint8_t>{'M', 'a', 'n'}), "TWFu");
    EXPECT_EQ(base64_encode(std::vector<std::uint8_t>{'M', 'a'}), "TWE=");
    EXPECT_EQ(base64_encode(std::vector<std::uint8_t>{'M'}), "TQ==");
}

}  // namespace

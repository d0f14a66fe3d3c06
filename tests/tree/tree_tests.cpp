#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <random>
#include <tuple>

#include "spt/cc_mask.hpp"
#include "spt/component_tree.hpp"

namespace {

using spt::ComponentTree;
using spt::TreeKind;

struct Img {
    std::uint32_t w, h;
    std::vector<std::uint16_t> v;
};

Img disc_image(std::uint32_t size, double cx, double cy, double radius, std::uint16_t inside) {
    Img img{size, size, std::vector<std::uint16_t>(size * size, 0)};
    for (std::uint32_t y = 0; y < size; ++y)
        for (std::uint32_t x = 0; x < size; ++x)
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= radius * radius) img.v[y * size + x] = inside;
    return img;
}

// The paper's Fig. 2: nested triangles and nested discs on a background, 4 upper level sets.
Img figure2_image() {
    Img img{120, 80, std::vector<std::uint16_t>(120 * 80, 20)};
    auto in_triangle = [](double x, double y, double cx, double cy, double s) {
        return y <= cy + s / 2 && y >= cy - s / 2 && std::abs(x - cx) <= (y - (cy - s / 2)) / 2 + 0.5;
    };
    for (std::uint32_t y = 0; y < img.h; ++y) {
        for (std::uint32_t x = 0; x < img.w; ++x) {
            std::uint16_t& p = img.v[y * img.w + x];
            for (int k = 0; k < 3; ++k) {
                if (in_triangle(x, y, 30, 40, 60 - 18.0 * k)) p = std::uint16_t(80 + 60 * k);
                const double r = 26 - 8.0 * k;
                if ((x - 88.0) * (x - 88.0) + (y - 40.0) * (y - 40.0) <= r * r) p = std::uint16_t(80 + 60 * k);
            }
        }
    }
    return img;
}

ComponentTree build(const Img& img, TreeKind kind = TreeKind::Max, int connectivity = 8, int bits = 8) {
    return spt::build_component_tree(img.v.data(), img.w, img.h, bits, kind, connectivity);
}

bool is_ancestor_or_self(const spt::NodeArrays& t, std::uint32_t a, std::uint32_t n) {
    while (true) {
        if (n == a) return true;
        if (n == 0) return false;
        n = t.parent[n];
    }
}

// Brute force per node: the CC is every pixel whose node descends from it.
void check_attributes_brute_force(const Img& img, const ComponentTree& tree) {
    const auto& t = tree.nodes;
    for (std::uint32_t n = 0; n < t.size(); ++n) {
        std::uint64_t area = 0, perimeter = 0;
        std::uint32_t x0 = img.w, y0 = img.h, x1 = 0, y1 = 0;
        auto in_cc = [&](std::int64_t x, std::int64_t y) {
            if (x < 0 || y < 0 || x >= img.w || y >= img.h) return false;
            return is_ancestor_or_self(t, n, tree.pixel_node[y * img.w + x]);
        };
        for (std::uint32_t y = 0; y < img.h; ++y) {
            for (std::uint32_t x = 0; x < img.w; ++x) {
                if (!in_cc(x, y)) continue;
                ++area;
                x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + 1), y1 = std::max(y1, y + 1);
                perimeter += !in_cc(x - 1, y) + !in_cc(x + 1, y) + !in_cc(x, y - 1) + !in_cc(x, y + 1);
            }
        }
        ASSERT_EQ(t.area[n], area) << "node " << n;
        ASSERT_EQ(t.perimeter[n], perimeter) << "node " << n;
        ASSERT_EQ(t.x0[n], x0);
        ASSERT_EQ(t.y0[n], y0);
        ASSERT_EQ(t.x1[n], x1);
        ASSERT_EQ(t.y1[n], y1);
        if (n > 0) {
            ASSERT_LT(t.parent[n], n);
            ASSERT_EQ(t.depth[n], t.depth[t.parent[n]] + 1);
        }
    }
}

Img random_image(std::uint32_t w, std::uint32_t h, int levels, unsigned seed) {
    std::mt19937 rng(seed);
    Img img{w, h, std::vector<std::uint16_t>(w * h)};
    for (auto& v : img.v) v = std::uint16_t(rng() % levels);
    return img;
}

TEST(ComponentTree, DiscAreaPerimeterAndTwoNodes) {
    const Img img = disc_image(64, 31.5, 31.5, 20, 200);
    const auto tree = build(img);
    ASSERT_EQ(tree.nodes.size(), 2u);
    std::uint64_t inside = 0;
    for (auto v : img.v) inside += v == 200;
    EXPECT_EQ(tree.nodes.area[1], inside);
    EXPECT_EQ(tree.nodes.area[0], 64u * 64u);
    EXPECT_EQ(tree.nodes.perimeter[0], 4u * 64u);
    // A digital disc of radius 20: its 4-connected boundary length is about 8r (staircase).
    EXPECT_NEAR(double(tree.nodes.perimeter[1]), 8 * 20.0, 8.0);
    EXPECT_EQ(tree.nodes.level[1], 200);
    check_attributes_brute_force(img, tree);
}

TEST(ComponentTree, SquareCircularityIsPiOverFour) {
    Img img{40, 40, std::vector<std::uint16_t>(1600, 5)};
    for (int y = 10; y < 30; ++y)
        for (int x = 10; x < 30; ++x) img.v[y * 40 + x] = 9;
    const auto tree = build(img);
    ASSERT_EQ(tree.nodes.size(), 2u);
    EXPECT_EQ(tree.nodes.area[1], 400u);
    EXPECT_EQ(tree.nodes.perimeter[1], 80u);
    EXPECT_NEAR(spt::circularity(tree.nodes, 1), 3.14159265 / 4, 1e-6);
    EXPECT_NEAR(spt::complexity(tree.nodes, 1), 0.2, 1e-12);
}

TEST(ComponentTree, PaperFigure2HasSevenNodes) {
    const Img img = figure2_image();
    for (int connectivity : {4, 8}) {
        const auto tree = build(img, TreeKind::Max, connectivity);
        EXPECT_EQ(tree.nodes.size(), 7u) << "connectivity " << connectivity;
        check_attributes_brute_force(img, tree);
    }
}

TEST(ComponentTree, AttributesMatchBruteForceOnRandomImages) {
    for (unsigned seed = 1; seed <= 4; ++seed) {
        const Img img = random_image(23, 17, seed * 3, seed);
        for (int connectivity : {4, 8})
            for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) check_attributes_brute_force(img, build(img, kind, connectivity));
    }
}

TEST(ComponentTree, MinTreeIsMaxTreeOfInverted) {
    const Img img = random_image(40, 30, 12, 7);
    Img inverted = img;
    for (auto& v : inverted.v) v = std::uint16_t(255 - v);
    for (int connectivity : {4, 8}) {
        const auto min_tree = build(img, TreeKind::Min, connectivity);
        const auto max_tree = build(inverted, TreeKind::Max, connectivity);
        ASSERT_EQ(min_tree.nodes.parent, max_tree.nodes.parent);
        ASSERT_EQ(min_tree.nodes.area, max_tree.nodes.area);
        ASSERT_EQ(min_tree.nodes.perimeter, max_tree.nodes.perimeter);
        ASSERT_EQ(min_tree.pixel_node, max_tree.pixel_node);
        for (std::size_t n = 0; n < min_tree.nodes.size(); ++n)
            ASSERT_EQ(min_tree.nodes.level[n], 255 - max_tree.nodes.level[n]);
    }
}

TEST(ComponentTree, PixelMapRebuildsTheImageExactly) {
    Img img = random_image(64, 48, 65536, 11);
    for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        const auto tree = build(img, kind, 8, 16);
        EXPECT_EQ(spt::levels_from_pixel_map(tree.nodes, tree.pixel_node), img.v);
    }
}

TEST(ComponentTree, SixteenBitLevelsKept) {
    const Img img = disc_image(32, 15.5, 15.5, 9, 40000);
    const auto tree = build(img, TreeKind::Max, 8, 16);
    ASSERT_EQ(tree.nodes.size(), 2u);
    EXPECT_EQ(tree.nodes.level[1], 40000);
}

// A filtered tree must be exactly the tree of the filtered image (it is a connected filter).
void expect_simplified_equals_rebuilt(const Img& img, const std::vector<std::uint8_t>& keep, int connectivity) {
    auto tree = build(img, TreeKind::Max, connectivity);
    spt::simplify_tree(tree, keep);
    Img filtered{img.w, img.h, spt::levels_from_pixel_map(tree.nodes, tree.pixel_node)};
    const auto rebuilt = build(filtered, TreeKind::Max, connectivity);
    // Same nodes, possibly numbered differently among equal levels: compare as sorted sets.
    auto signature = [](const spt::NodeArrays& t) {
        std::vector<std::tuple<std::uint16_t, std::uint64_t, std::uint64_t, std::uint32_t, std::uint32_t>> s;
        for (std::size_t n = 0; n < t.size(); ++n) s.emplace_back(t.level[n], t.area[n], t.perimeter[n], t.x0[n], t.y0[n]);
        std::sort(s.begin(), s.end());
        return s;
    };
    EXPECT_EQ(rebuilt.nodes.size(), tree.nodes.size());
    EXPECT_EQ(signature(rebuilt.nodes), signature(tree.nodes));
}

TEST(ComponentTree, AreaFilterIsTheTreeOfTheAreaOpening) {
    const Img img = random_image(50, 40, 6, 3);
    const auto tree = build(img);
    std::vector<std::uint8_t> keep(tree.nodes.size());
    for (std::size_t n = 0; n < keep.size(); ++n) keep[n] = tree.nodes.area[n] >= 12;
    expect_simplified_equals_rebuilt(img, keep, 8);
}

TEST(ComponentTree, LevelRemovalIsTheTreeOfTheQuantizedImage) {
    const Img img = random_image(50, 40, 20, 5);
    const auto tree = build(img, TreeKind::Max, 4);
    std::vector<std::uint8_t> keep(tree.nodes.size());
    for (std::size_t n = 0; n < keep.size(); ++n) keep[n] = tree.nodes.level[n] % 3 == 0;
    expect_simplified_equals_rebuilt(img, keep, 4);
}

TEST(CcMask, EqualsTheDescendantsOfTheNode) {
    const Img img = random_image(31, 22, 5, 9);
    const auto tree = build(img, TreeKind::Max, 8);
    const auto index = spt::build_subtree_index(tree.nodes, tree.pixel_node);
    spt::CcMask mask;
    for (std::uint32_t n = 0; n < tree.nodes.size(); ++n) {
        spt::extract_cc_mask(tree.nodes, index, img.w, n, 1, mask);
        std::uint64_t count = 0;
        for (int y = 0; y < mask.height; ++y) {
            for (int x = 0; x < mask.width; ++x) {
                const int ix = x + mask.origin_x, iy = y + mask.origin_y;
                const bool expected = ix >= 0 && iy >= 0 && ix < int(img.w) && iy < int(img.h) &&
                                      is_ancestor_or_self(tree.nodes, n, tree.pixel_node[iy * img.w + ix]);
                ASSERT_EQ(mask.inside[y * mask.width + x] != 0, expected) << "node " << n;
                count += expected;
            }
        }
        ASSERT_EQ(count, tree.nodes.area[n]);
    }
}

TEST(CcMask, FillsOnlySmallHoles) {
    // A 20x12 block with a 3x3 hole, a 5x5 hole and a notch open to the outside, in a crop
    // with the 1-pixel zero margin.
    spt::CcMask mask;
    mask.width = 22;
    mask.height = 14;
    mask.inside.assign(22 * 14, 0);
    auto at = [&](int x, int y) -> std::uint8_t& { return mask.inside[std::size_t(y) * 22 + x]; };
    for (int y = 1; y <= 12; ++y)
        for (int x = 1; x <= 20; ++x) at(x, y) = 1;
    for (int y = 3; y < 6; ++y)
        for (int x = 3; x < 6; ++x) at(x, y) = 0;    // 9 px
    for (int y = 4; y < 9; ++y)
        for (int x = 10; x < 15; ++x) at(x, y) = 0;  // 25 px
    for (int y = 1; y < 4; ++y) at(17, y) = 0;       // notch touching the outside
    at(18, 9) = 0;  // one pixel that touches the 5x5 hole only diagonally: its own 1-px hole
    at(15, 9) = 0;  // 4-adjacent to nothing but the shape: a 1-px hole
    std::vector<std::int32_t> scratch;
    spt::fill_small_holes(mask, 10, 8, scratch);
    EXPECT_EQ(at(4, 4), 1);    // small hole filled
    EXPECT_EQ(at(12, 6), 0);   // big hole kept
    EXPECT_EQ(at(17, 2), 0);   // the notch is outside, never filled
    EXPECT_EQ(at(18, 9), 1);
    EXPECT_EQ(at(15, 9), 1);
    EXPECT_EQ(at(0, 0), 0);    // the margin
    std::size_t filled = 0;
    for (auto v : mask.inside) filled += v;
    EXPECT_EQ(filled, 20u * 12u - 25u - 3u);
}

TEST(LayerSelection, QuantizedTreeIsTheTreeOfTheQuantizedImage) {
    const Img img = random_image(60, 45, 256, 13);
    for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        auto tree = build(img, kind, 8);
        // Each set holds the root's level (the minimum for a max-tree, the maximum for a min-tree).
        const std::vector<std::uint16_t> sel = kind == TreeKind::Max ? std::vector<std::uint16_t>{0, 40, 41, 100, 180}
                                                                      : std::vector<std::uint16_t>{40, 41, 100, 180, 255};
        spt::quantize_tree_levels(tree, sel, kind);
        // Quantize the image directly and rebuild.
        Img q = img;
        for (auto& v : q.v) {
            if (kind == TreeKind::Max) {
                std::uint16_t best = sel.front();
                for (auto s : sel) if (s <= v) best = s;
                v = best;
            } else {
                std::uint16_t best = sel.back();
                for (auto it = sel.rbegin(); it != sel.rend(); ++it) if (*it >= v) best = *it;
                v = best;
            }
        }
        EXPECT_EQ(spt::levels_from_pixel_map(tree.nodes, tree.pixel_node), q.v);
        const auto rebuilt = build(q, kind, 8);
        EXPECT_EQ(rebuilt.nodes.size(), tree.nodes.size());
    }
}

TEST(LayerSelection, SelectsExactlyLPlusRootOnARamp) {
    Img img{256, 4, std::vector<std::uint16_t>(1024)};
    for (std::uint32_t p = 0; p < img.v.size(); ++p) img.v[p] = std::uint16_t(p % 256);
    for (int layers : {5, 10, 21}) {
        const auto levels = spt::select_layers(img.v.data(), img.v.size(), 8, TreeKind::Max, layers, 5);
        EXPECT_EQ(levels.size(), std::size_t(layers) + 1) << "L=" << layers;
        EXPECT_EQ(levels.front(), 0);
    }
    // On a uniform ramp the step is the same everywhere, so 20 levels cannot be hit (255/12
    // gives 21, 255/13 gives 19): the documented fallback is the nearest count below.
    const auto levels = spt::select_layers(img.v.data(), img.v.size(), 8, TreeKind::Max, 20, 5);
    EXPECT_EQ(levels.size(), 19u + 1u);
}

}  // namespace

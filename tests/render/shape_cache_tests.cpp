// Shape cache: cached runs equal the rasterizer's, and a cached region re-render after any
// sequence of edits equals render_channel on the whole image.
#include <gtest/gtest.h>

#include <random>

#include "spt/errors.hpp"
#include "spt/render.hpp"
#include "synthetic.hpp"

using namespace spt;
using spt::test::add_spline;
using spt::test::begin_node;

namespace {

// Full-image 0/1 mask of a node's cached runs.
std::vector<std::uint8_t> cached_mask(const ShapeCache& cache, std::uint32_t node) {
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(cache.width) * cache.height, 0);
    for (const ShapeRun& r : cache.runs[node])
        for (int x = r.x_begin; x < r.x_end; ++x) mask[static_cast<std::size_t>(r.y) * cache.width + x] = 1;
    return mask;
}

// Control points [c0, c1) of a node.
std::pair<std::uint32_t, std::uint32_t> cp_range(const Channel& ch, std::uint32_t node) {
    const auto& sp = ch.splines;
    return {sp.spline_cp_offset[sp.node_spline_offset[node]], sp.spline_cp_offset[sp.node_spline_offset[node + 1]]};
}

// Two overlapping discs over a root at level 10.
Channel two_discs() {
    Channel ch;
    ch.has_splines = true;
    ch.tree.parent = {0, 0, 0};
    ch.tree.level = {10, 100, 50};
    begin_node(ch.splines);
    begin_node(ch.splines);
    add_spline(ch.splines, 0, {{10, 10, 4}});
    begin_node(ch.splines);
    add_spline(ch.splines, 1, {{14, 10, 4}, {20, 12, 3}});
    return ch;
}

}  // namespace

TEST(ShapeCache, RunsAreTheRasterizerShapes) {
    const int w = 150, h = 110;  // width not a multiple of 64
    const Channel ch = test::random_channel(41, 600, w, h, TreeKind::Max, 0.02);
    RenderOptions o1, o3;
    o1.threads = 1;
    o3.threads = 3;
    const ShapeCache cache = build_shape_cache(ch, w, h, o1);
    const ShapeCache cache3 = build_shape_cache(ch, w, h, o3);
    ASSERT_EQ(cache.runs.size(), ch.tree.size());
    EXPECT_TRUE(cache.runs[0].empty());  // the root is never painted
    RasterScratch scratch;
    NodeMask mask;
    for (std::uint32_t v = 1; v < ch.tree.size(); ++v) {
        EXPECT_EQ(node_mask(ch.splines, v, w, h), cached_mask(cache, v)) << "node " << v;
        rasterize_node(ch.splines, v, w, h, scratch, mask);
        const PixelRect e = cache.extent[v];
        EXPECT_EQ(e.x0, mask.x0);
        EXPECT_EQ(e.y0, mask.y0);
        EXPECT_EQ(e.x1 - e.x0, mask.width);
        EXPECT_EQ(e.y1 - e.y0, mask.height);
        const PixelRect b = node_bbox(ch.splines, v, w, h);
        EXPECT_TRUE(cache.box[v].x0 == b.x0 && cache.box[v].y0 == b.y0 && cache.box[v].x1 == b.x1 &&
                    cache.box[v].y1 == b.y1);
        // Rows ascending, runs left to right, disjoint and not touching (maximal runs).
        const auto& runs = cache.runs[v];
        for (std::size_t i = 1; i < runs.size(); ++i)
            EXPECT_TRUE(runs[i].y > runs[i - 1].y || runs[i].x_begin > runs[i - 1].x_end) << "node " << v;
        // Independent of the thread count.
        ASSERT_EQ(cache3.runs[v].size(), runs.size());
        for (std::size_t i = 0; i < runs.size(); ++i)
            EXPECT_TRUE(cache3.runs[v][i].y == runs[i].y && cache3.runs[v][i].x_begin == runs[i].x_begin &&
                        cache3.runs[v][i].x_end == runs[i].x_end);
    }
    EXPECT_GT(shape_cache_bytes(cache), sizeof(ShapeRun) * ch.tree.size());
}

// A random sequence of interactive edits, each followed by a cached re-render of the region
// the edit can change; after every step the image must equal a full render.
TEST(ShapeCache, RandomEditsEqualFullRender) {
    const int w = 150, h = 110;
    for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        Channel ch = test::random_channel(kind == TreeKind::Max ? 7 : 8, 1500, w, h, kind, 0.01);
        const std::size_t n = ch.tree.size();
        ch.removed.assign(n, 0);
        std::vector<std::uint8_t> subset;  // empty until the first subset edit
        RenderOptions opt;
        ShapeCache cache = build_shape_cache(ch, w, h, opt);
        std::vector<std::uint16_t> image = render_channel(ch, w, h, opt);
        std::mt19937 rng(kind == TreeKind::Max ? 3 : 4);
        auto pick = [&] { return 1 + static_cast<std::uint32_t>(rng() % (n - 1)); };
        int moves = 0;
        for (int step = 0; step < 150; ++step) {
            PixelRect region;
            const int op = static_cast<int>(rng() % 6);
            if (op <= 1) {  // move a node's control points (sometimes partly off the image)
                const std::uint32_t v = pick();
                const PixelRect before = cache.box[v];
                const auto [c0, c1] = cp_range(ch, v);
                const float dx = static_cast<float>(static_cast<int>(rng() % 41) - 20);
                const float dy = static_cast<float>(static_cast<int>(rng() % 21) - 10);
                const float s = 0.6f + 0.1f * static_cast<float>(rng() % 8);
                for (std::uint32_t c = c0; c < c1; ++c) {
                    ch.splines.x[c] += op == 0 ? dx : 3.f * dx;
                    ch.splines.y[c] += dy;
                    ch.splines.r[c] *= s;
                }
                const PixelRect dirty = update_shape_cache(cache, ch, v, w, h);
                // Both the tight region update_shape_cache returns and the conservative one.
                region = step % 2 == 0 ? dirty : unite(before, cache.box[v]);
                ++moves;
            } else if (op == 2) {  // remove or restore a node
                const std::uint32_t v = pick();
                ch.removed[v] ^= 1;
                region = cache.extent[v];
            } else if (op == 3) {  // set a level: random, or another node's (ties)
                const std::uint32_t v = pick();
                ch.tree.level[v] = rng() % 2 == 0 ? static_cast<std::uint16_t>(rng() % 256) : ch.tree.level[pick()];
                region = cache.extent[v];
            } else if (op == 4) {  // toggle a few nodes of the subset filter
                if (subset.empty()) subset.assign(n, 1);
                for (int k = 0; k < 5; ++k) {
                    const std::uint32_t v = pick();
                    subset[v] ^= 1;
                    region = unite(region, cache.extent[v]);
                }
                opt.node_subset = subset;
            } else {  // any rectangle, possibly reaching outside the image
                const int x0 = static_cast<int>(rng() % (w + 40)) - 20, y0 = static_cast<int>(rng() % (h + 40)) - 20;
                region = {x0, y0, x0 + 1 + static_cast<int>(rng() % 90), y0 + 1 + static_cast<int>(rng() % 70)};
            }
            render_region(ch, w, h, region, opt, image.data(), cache);
            ASSERT_EQ(image, render_channel(ch, w, h, opt)) << "step " << step << " op " << op;
        }
        EXPECT_GT(moves, 20);
        // The whole image from the cache equals the painter's reference.
        render_region(ch, w, h, PixelRect{0, 0, w, h}, opt, image.data(), cache);
        EXPECT_EQ(image, naive_render_channel(ch, w, h, opt));
    }
}

// The comparison above can fail: a geometry change without update_shape_cache renders the old
// shape, and only the node's own update repairs it.
TEST(ShapeCache, StaleCacheIsCaught) {
    Channel ch = two_discs();
    const int w = 40, h = 32;
    ShapeCache cache = build_shape_cache(ch, w, h);
    std::vector<std::uint16_t> image = render_channel(ch, w, h);
    const PixelRect before = cache.box[2];
    for (float& x : ch.splines.x) x += 10.f;  // moves both nodes
    const PixelRect whole{0, 0, w, h};
    render_region(ch, w, h, whole, {}, image.data(), cache);
    EXPECT_NE(image, render_channel(ch, w, h));  // stale shapes
    update_shape_cache(cache, ch, 2, w, h);
    render_region(ch, w, h, whole, {}, image.data(), cache);
    EXPECT_NE(image, render_channel(ch, w, h));  // node 1 still stale
    update_shape_cache(cache, ch, 1, w, h);
    render_region(ch, w, h, whole, {}, image.data(), cache);
    EXPECT_EQ(image, render_channel(ch, w, h));
    EXPECT_NE(before.x0, cache.box[2].x0);
    // Tree order for either kind of tree: node 2 (level 50) is painted after node 1 (100).
    for (const TreeKind kind : {TreeKind::Min, TreeKind::Max}) {
        ch.kind = kind;
        render_region(ch, w, h, whole, {}, image.data(), cache);
        EXPECT_EQ(image, render_channel(ch, w, h));
        EXPECT_EQ(image[10 * w + 22], 50);
    }
}

// A node big enough for update_shape_cache to split it over threads gets the same runs for
// any thread count, equal to the rasterizer's.
TEST(ShapeCache, SplitUpdateOfABigNodeIsExact) {
    const int w = 200, h = 150;
    Channel ch;
    ch.has_splines = true;
    ch.kind = TreeKind::Max;
    ch.tree.parent = {0, 0, 0};
    ch.tree.level = {0, 40, 90};
    begin_node(ch.splines);
    begin_node(ch.splines);
    std::mt19937 rng(12);
    for (int s = 0; s < 700; ++s) {  // ~2800 control points, some reaching off the image
        const int d = static_cast<int>(rng() % 4);
        add_spline(ch.splines, d,
                   test::random_cps(rng, d, static_cast<float>(rng() % (w + 20)) - 10.f,
                                    static_cast<float>(rng() % (h + 20)) - 10.f, 12.f, 0.f, 6.f, 3 - d));
    }
    begin_node(ch.splines);
    add_spline(ch.splines, 2, {{50, 50, 10}, {90, 70, 4}, {150, 40, 8}});
    ASSERT_GE(ch.splines.x.size(), 2048u);
    ShapeCache one = build_shape_cache(ch, w, h);
    ShapeCache many = one;
    for (float& x : ch.splines.x) x += 2.5f;
    update_shape_cache(one, ch, 1, w, h, 1);
    update_shape_cache(many, ch, 1, w, h, 3);
    ASSERT_EQ(one.runs[1].size(), many.runs[1].size());
    for (std::size_t i = 0; i < one.runs[1].size(); ++i)
        ASSERT_TRUE(one.runs[1][i].y == many.runs[1][i].y && one.runs[1][i].x_begin == many.runs[1][i].x_begin &&
                    one.runs[1][i].x_end == many.runs[1][i].x_end)
            << "run " << i;
    EXPECT_EQ(cached_mask(many, 1), node_mask(ch.splines, 1, w, h));
    update_shape_cache(many, ch, 2, w, h, 3);
    std::vector<std::uint16_t> image(static_cast<std::size_t>(w) * h, 0);
    render_region(ch, w, h, PixelRect{0, 0, w, h}, {}, image.data(), many);
    EXPECT_EQ(image, render_channel(ch, w, h));
}

TEST(ShapeCache, LargeRegionsAreThreadCountIndependent) {
    const int w = 300, h = 240;  // above the parallel threshold
    Channel ch = test::random_channel(17, 3000, w, h, TreeKind::Min, 0.005);
    const ShapeCache cache = build_shape_cache(ch, w, h);
    const auto full = render_channel(ch, w, h);
    for (int threads : {1, 2, 3}) {
        RenderOptions opt;
        opt.threads = threads;
        std::vector<std::uint16_t> image(full.size(), 0);
        render_region(ch, w, h, PixelRect{-5, -5, w + 5, h + 5}, opt, image.data(), cache);
        EXPECT_EQ(image, full) << threads << " threads";
    }
}

TEST(ShapeCache, InterpolationFallsBackToTheFullRender) {
    const int w = 64, h = 48;
    const Channel ch = test::random_channel(5, 200, w, h, TreeKind::Max, 0.03);
    RenderOptions opt;
    opt.interpolate = true;
    const ShapeCache cache = build_shape_cache(ch, w, h, opt);
    std::vector<std::uint16_t> image(static_cast<std::size_t>(w) * h, 0);
    const PixelRect region{10, 5, 40, 30};
    render_region(ch, w, h, region, opt, image.data(), cache);
    const auto smooth = render_channel(ch, w, h, opt);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool inside = x >= region.x0 && x < region.x1 && y >= region.y0 && y < region.y1;
            const std::size_t p = static_cast<std::size_t>(y) * w + x;
            ASSERT_EQ(image[p], inside ? smooth[p] : 0) << x << "," << y;
        }
}

TEST(ShapeCache, NoSplinesGivesTheRootLevel) {
    Channel ch;
    ch.tree.parent = {0, 0};
    ch.tree.level = {7, 9};
    ShapeCache cache = build_shape_cache(ch, 5, 4);
    std::vector<std::uint16_t> image(20, 0);
    render_region(ch, 5, 4, PixelRect{0, 0, 5, 4}, {}, image.data(), cache);
    EXPECT_EQ(image, std::vector<std::uint16_t>(20, 7));
    EXPECT_TRUE(update_shape_cache(cache, ch, 1, 5, 4).empty());
}

TEST(ShapeCache, MismatchesAreDataErrors) {
    Channel ch = two_discs();
    ShapeCache cache = build_shape_cache(ch, 40, 32);
    std::vector<std::uint16_t> image(40 * 32, 0);
    auto expect_data_error = [](auto&& f) {
        try {
            f();
            ADD_FAILURE() << "no error";
        } catch (const Error& e) {
            EXPECT_EQ(e.exit_code, kExitData);
        }
    };
    const PixelRect whole{0, 0, 40, 32};
    expect_data_error([&] { render_region(ch, 40, 31, whole, {}, image.data(), cache); });  // other size
    expect_data_error([&] { update_shape_cache(cache, ch, 3, 40, 32); });                    // no such node
    RenderOptions spacing;
    spacing.max_spacing_px = 0.25;
    expect_data_error([&] { render_region(ch, 40, 32, whole, spacing, image.data(), cache); });
    // A node more in the channel than in the cache.
    ch.tree.parent.push_back(0);
    ch.tree.level.push_back(30);
    begin_node(ch.splines);
    add_spline(ch.splines, 0, {{30, 20, 3}});
    expect_data_error([&] { render_region(ch, 40, 32, whole, {}, image.data(), cache); });
    expect_data_error([&] { update_shape_cache(cache, ch, 3, 40, 32); });
    cache = build_shape_cache(ch, 40, 32);
    render_region(ch, 40, 32, whole, {}, image.data(), cache);
    EXPECT_EQ(image, render_channel(ch, 40, 32));
}

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "paint_rules.hpp"  // detail::repeated_splines (white-box: the flags, not only the image)
#include "spt/errors.hpp"
#include "spt/render.hpp"
#include "spt/render_image.hpp"
#include "synthetic.hpp"

using namespace spt;
using spt::test::add_spline;
using spt::test::begin_node;
using spt::test::Cp;

namespace {

// A row kernel for the lifetime of the guard (the default is the best the CPU has).
struct UseRowKernel {
    explicit UseRowKernel(RowKernel k) { set_row_kernel(k); }
    ~UseRowKernel() { set_row_kernel(best_row_kernel()); }
};

// The row kernels this CPU can run other than its default (the best one).
std::vector<RowKernel> other_row_kernels() {
    std::vector<RowKernel> out;
    for (RowKernel k : {RowKernel::Scalar, RowKernel::Avx2, RowKernel::Avx512})
        if (k < best_row_kernel()) out.push_back(k);
    return out;
}

// Compares the span rasterizer with the naive disc-by-disc reference, pixel by pixel, and
// checks that the mask bbox is tight; every other row kernel must give the same mask. Returns
// the covered pixel count.
std::size_t expect_matches_naive(const Splines& sp, std::uint32_t node, int w, int h) {
    RasterScratch scratch;
    NodeMask mask;
    rasterize_node(sp, node, w, h, scratch, mask);
    for (RowKernel k : other_row_kernels()) {
        UseRowKernel use(k);
        NodeMask other;
        rasterize_node(sp, node, w, h, scratch, other);
        EXPECT_EQ(mask.x0, other.x0);
        EXPECT_EQ(mask.y0, other.y0);
        EXPECT_EQ(mask.width, other.width);
        EXPECT_EQ(mask.inside, other.inside) << "node " << node << ": row kernel " << int(k) << " differs";
    }
    std::vector<std::uint8_t> naive;
    naive_rasterize_node(sp, node, w, h, naive);
    std::size_t covered = 0, mismatches = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool a = mask.at(x, y), b = naive[static_cast<std::size_t>(y) * w + x] != 0;
            covered += b;
            mismatches += a != b;
        }
    EXPECT_EQ(mismatches, 0u) << "node " << node;
    if (!mask.empty()) {
        EXPECT_GE(mask.x0, 0);
        EXPECT_GE(mask.y0, 0);
        EXPECT_LE(mask.x0 + mask.width, w);
        EXPECT_LE(mask.y0 + mask.height, h);
        bool top = false, bottom = false, left = false, right = false;
        for (int x = 0; x < mask.width; ++x) {
            top |= mask.inside[x] != 0;
            bottom |= mask.inside[static_cast<std::size_t>(mask.height - 1) * mask.width + x] != 0;
        }
        for (int y = 0; y < mask.height; ++y) {
            left |= mask.inside[static_cast<std::size_t>(y) * mask.width] != 0;
            right |= mask.inside[static_cast<std::size_t>(y) * mask.width + mask.width - 1] != 0;
        }
        EXPECT_TRUE(top && bottom && left && right) << "bbox not tight, node " << node;
    } else {
        EXPECT_EQ(covered, 0u);
    }
    return covered;
}

Splines one_node(int degree, const std::vector<Cp>& cps) {
    Splines sp;
    begin_node(sp);
    add_spline(sp, degree, cps);
    return sp;
}

}  // namespace

TEST(SampleSpline, SpacingAndEndpoints) {
    std::mt19937 rng(7);
    for (int trial = 0; trial < 200; ++trial) {
        const int d = 1 + trial % 3;
        const auto cps = test::random_cps(rng, d, 50.f, 50.f, 30.f, 0.f, 5.f);
        std::vector<float> x, y, r;
        for (const auto& c : cps) {
            x.push_back(c.x);
            y.push_back(c.y);
            r.push_back(c.r);
        }
        const int n = static_cast<int>(cps.size());
        std::vector<SplinePoint> s;
        sample_spline(d, x.data(), y.data(), r.data(), n, 0.5, s);
        ASSERT_GE(s.size(), 2u);
        const SplinePoint a = evaluate_spline(d, x.data(), y.data(), r.data(), n, 0.0);
        const SplinePoint b = evaluate_spline(d, x.data(), y.data(), r.data(), n, 1.0);
        EXPECT_DOUBLE_EQ(s.front().x, a.x);
        EXPECT_DOUBLE_EQ(s.front().y, a.y);
        EXPECT_DOUBLE_EQ(s.back().x, b.x);
        EXPECT_DOUBLE_EQ(s.back().r, b.r);
        // Clamped: end points are the end control points.
        EXPECT_NEAR(s.front().x, x.front(), 1e-5);
        EXPECT_NEAR(s.back().y, y.back(), 1e-5);
        for (std::size_t i = 1; i < s.size(); ++i)
            ASSERT_LE(std::hypot(s[i].x - s[i - 1].x, s[i].y - s[i - 1].y), 0.5 + 1e-12);
    }
}

TEST(SampleSpline, DiscSamplesFollowTheLocalRadius) {
    // A branch tapering from r = 40 to r = 0: the disc sampler's gaps stay within the local bound
    // max(spacing, sqrt(8 kScallopDepth (min r + 0.5))), and the thick end needs far fewer samples
    // than the uniform sampler.
    for (int d = 1; d <= 3; ++d) {
        const int n = d + 3;
        std::vector<float> x, y, r;
        for (int i = 0; i < n; ++i) {
            x.push_back(30.f * static_cast<float>(i));
            y.push_back(i % 2 == 0 ? 0.f : 6.f);
            r.push_back(40.f * static_cast<float>(n - 1 - i) / static_cast<float>(n - 1));
        }
        std::vector<SplinePoint> discs, uniform;
        sample_spline_discs(d, x.data(), y.data(), r.data(), n, 0.5, discs);
        sample_spline(d, x.data(), y.data(), r.data(), n, 0.5, uniform);
        ASSERT_GE(discs.size(), 2u);
        EXPECT_DOUBLE_EQ(discs.front().x, uniform.front().x);
        EXPECT_DOUBLE_EQ(discs.back().r, uniform.back().r);
        for (std::size_t i = 1; i < discs.size(); ++i) {
            const double R = std::max(0.0, std::min(discs[i].r, discs[i - 1].r) + 0.5);
            const double bound = std::max(0.5, std::sqrt(8.0 * kScallopDepth * R));
            ASSERT_LE(std::hypot(discs[i].x - discs[i - 1].x, discs[i].y - discs[i - 1].y), bound + 1e-12);
        }
        EXPECT_LT(discs.size() * 3, uniform.size()) << "degree " << d;
    }
}

TEST(SampleSpline, ConcentricDiscsKeepTheirRadiusBulge) {
    // Every control point at one place, radii 1, 12, 12, 1: the curve has no length, yet the
    // disc at t = 0.5 (radius 9.25) is the shape, so the samples must reach it.
    const float x[] = {0, 0, 0, 0}, y[] = {0, 0, 0, 0}, r[] = {1, 12, 12, 1};
    for (const bool discs : {false, true}) {
        std::vector<SplinePoint> s;
        if (discs)
            sample_spline_discs(3, x, y, r, 4, 0.5, s);
        else
            sample_spline(3, x, y, r, 4, 0.5, s);
        double largest = 0;
        for (const SplinePoint& p : s) largest = std::max(largest, p.r);
        EXPECT_NEAR(largest, 9.25, 1e-9) << (discs ? "discs" : "uniform");
    }
}

TEST(SampleSpline, RadiusBulgeInsideASpanIsSampled) {
    // One cubic span 12 px long whose radius bulges from 2 to ~24 and back: the local gap bound
    // alone would allow 3 samples that miss the bulge. Every dense curve disc must lie within
    // half the largest gap (+ the scallop depth) of a single sampled disc.
    const float x[] = {0, 4, 8, 12}, y[] = {0, 0, 0, 0}, r[] = {2, 32, 32, 2};
    std::vector<SplinePoint> s;
    sample_spline_discs(3, x, y, r, 4, 0.5, s);
    ASSERT_GE(s.size(), 2u);
    double largest_gap = 0;
    for (std::size_t i = 1; i < s.size(); ++i)
        largest_gap = std::max(largest_gap, std::hypot(s[i].x - s[i - 1].x, s[i].y - s[i - 1].y));
    const double slack = 0.5 * largest_gap + kScallopDepth + 1e-9;
    for (int k = 0; k <= 1000; ++k) {
        const SplinePoint q = evaluate_spline(3, x, y, r, 4, k / 1000.0);
        double best = -1e9;  // max over samples of r_s - |q - s| - r_q: >= 0 when inside one disc
        for (const SplinePoint& p : s) best = std::max(best, p.r - std::hypot(q.x - p.x, q.y - p.y) - q.r);
        ASSERT_GE(best, -slack) << "t = " << k / 1000.0 << ", r = " << q.r;
    }
    EXPECT_LE(largest_gap, 6.0);
}

// Splines with control points far off the view (a shape perturbed or stretched off the image):
// the parts whose discs cannot reach the view are not sampled, and the parts that can are
// covered as densely as before. The cover test is the one above: every disc of a dense
// reference that reaches the view lies within half the largest gap (+ the scallop depth) of a
// single sampled disc.
TEST(SampleSpline, PartsThatCannotReachTheViewAreLeftOut) {
    const PixelRect view{0, 0, 96, 80};
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> in_x(0.f, 95.f), in_y(0.f, 79.f), radius(0.f, 6.f), far(-2500.f, 2500.f);
    std::size_t all_samples = 0, view_samples = 0;
    for (int trial = 0; trial < 36; ++trial) {
        const int d = 1 + trial % 3, n = trial % 6 < 3 ? d + 1 : d + 4;
        std::vector<float> x, y, r;
        for (int i = 0; i < n; ++i) {
            const bool off = i % 2 == trial % 2;
            x.push_back(off ? far(rng) : in_x(rng));
            y.push_back(off ? far(rng) : in_y(rng));
            r.push_back(radius(rng));
        }
        x[0] = 3000.f;  // at least one control point well past the margin
        std::vector<SplinePoint> all, seen, dense;
        sample_spline_discs(d, x.data(), y.data(), r.data(), n, 0.5, all);
        sample_spline_discs(d, x.data(), y.data(), r.data(), n, 0.5, seen, &view);
        sample_spline(d, x.data(), y.data(), r.data(), n, 0.05, dense);
        all_samples += all.size();
        view_samples += seen.size();
        double largest_gap = 0;
        for (std::size_t i = 1; i < seen.size(); ++i)
            largest_gap = std::max(largest_gap, std::hypot(seen[i].x - seen[i - 1].x, seen[i].y - seen[i - 1].y));
        const double slack = 0.5 * std::min(largest_gap, 6.5) + kScallopDepth + 0.05 + 1e-9;
        for (const SplinePoint& q : dense) {
            const double R = q.r + 0.5;
            if (q.x + R < view.x0 - 1 || q.x - R > view.x1 || q.y + R < view.y0 - 1 || q.y - R > view.y1) continue;
            double best = -1e9;
            for (const SplinePoint& p : seen) best = std::max(best, p.r - std::hypot(q.x - p.x, q.y - p.y) - q.r);
            ASSERT_GE(best, -slack) << "trial " << trial << ": a disc at " << q.x << "," << q.y << " r " << q.r;
        }
    }
    EXPECT_LT(view_samples * 10, all_samples);
}

TEST(SampleSpline, SplinesNearTheViewAreSampledWhole) {
    // Control points within 64 px of the view: the same samples, bit for bit, as without a view.
    const PixelRect view{0, 0, 96, 80};
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> nx(-64.f, 159.f), ny(-64.f, 143.f), radius(0.f, 9.f);
    for (int trial = 0; trial < 300; ++trial) {
        const int d = 1 + trial % 3, n = d + 1 + trial % 5;
        std::vector<float> x, y, r;
        for (int i = 0; i < n; ++i) {
            x.push_back(nx(rng));
            y.push_back(ny(rng));
            r.push_back(radius(rng));
        }
        std::vector<SplinePoint> all, seen;
        sample_spline_discs(d, x.data(), y.data(), r.data(), n, 0.5, all);
        sample_spline_discs(d, x.data(), y.data(), r.data(), n, 0.5, seen, &view);
        ASSERT_EQ(all.size(), seen.size()) << "trial " << trial;
        for (std::size_t i = 0; i < all.size(); ++i)
            ASSERT_TRUE(all[i].x == seen[i].x && all[i].y == seen[i].y && all[i].r == seen[i].r) << "trial " << trial;
    }
}

TEST(SampleSpline, DegreeZeroIsItsControlPoints) {
    const float x[] = {1, 5, 9}, y[] = {2, 2, 3}, r[] = {1, 2, 3};
    std::vector<SplinePoint> s;
    sample_spline(0, x, y, r, 3, 0.5, s);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[1].x, 5.0);
    EXPECT_EQ(s[2].r, 3.0);
}

TEST(SampleSpline, RejectsBadDegree) {
    const float x[] = {1, 5}, y[] = {2, 2}, r[] = {1, 2};
    std::vector<SplinePoint> s;
    EXPECT_THROW(sample_spline(2, x, y, r, 2, 0.5, s), spt::Error);
    EXPECT_THROW(sample_spline(4, x, y, r, 2, 0.5, s), spt::Error);
}

TEST(Rasterize, SingleDisc) {
    // r = 2 at an integer centre: radius 2.5 disc = 21 pixels.
    EXPECT_EQ(expect_matches_naive(one_node(0, {{10, 10, 2}}), 0, 32, 32), 21u);
    // r = 0: radius 0.5, only the centre pixel (and the 4 neighbours at distance exactly... no, 1 > 0.5).
    EXPECT_EQ(expect_matches_naive(one_node(0, {{10, 10, 0}}), 0, 32, 32), 1u);
    // r = -0.5: radius 0 covers the centre pixel only if it is exactly on it.
    EXPECT_EQ(expect_matches_naive(one_node(0, {{10, 10, -0.5f}}), 0, 32, 32), 1u);
    EXPECT_EQ(expect_matches_naive(one_node(0, {{10.2f, 10, -0.5f}}), 0, 32, 32), 0u);
    // r < -0.5: no disc.
    EXPECT_EQ(expect_matches_naive(one_node(0, {{10, 10, -2}}), 0, 32, 32), 0u);
    // Fractional centres and radii, boundary cases at exactly r + 0.5.
    for (float cx : {10.f, 10.25f, 10.5f, 10.75f})
        for (float rr : {0.f, 0.5f, 1.f, 1.5f, 2.2f, 3.f, 7.5f}) expect_matches_naive(one_node(0, {{cx, 9.5f, rr}}), 0, 32, 32);
    // Disc larger than the image, and one entirely outside.
    EXPECT_EQ(expect_matches_naive(one_node(0, {{16, 16, 100}}), 0, 32, 32), 32u * 32u);
    EXPECT_EQ(expect_matches_naive(one_node(0, {{-50, 16, 10}}), 0, 32, 32), 0u);
}

TEST(Rasterize, LineOfVaryingRadius) {
    const Splines sp = one_node(1, {{5, 5, 0.5f}, {50, 30, 6}});
    const std::size_t covered = expect_matches_naive(sp, 0, 64, 48);
    EXPECT_GT(covered, 300u);
}

TEST(Rasterize, RandomSplinesAllDegrees) {
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> u(-20.f, 100.f);
    Splines sp;
    const int nodes = 300;
    for (int n = 0; n < nodes; ++n) {
        begin_node(sp);
        const int ns = 1 + n % 3;
        for (int s = 0; s < ns; ++s) {
            const int d = (n + s) % 4;
            add_spline(sp, d, test::random_cps(rng, d, u(rng), u(rng), 25.f, -1.f, 12.f));
        }
    }
    std::size_t total = 0;
    for (int n = 0; n < nodes; ++n) total += expect_matches_naive(sp, static_cast<std::uint32_t>(n), 80, 70);
    EXPECT_GT(total, 1000u);
}

// node_shape_extent (the edit selector `inside` uses it) is the bbox of rasterize_node's pixels,
// on shapes inside, across and outside an 80x70 image, with negative radii among them.
TEST(Rasterize, ShapeExtentIsTheRasterizedBoundingBox) {
    std::mt19937 rng(43);
    std::uniform_real_distribution<float> u(-40.f, 120.f);
    Splines sp;
    const int nodes = 400;
    for (int n = 0; n < nodes; ++n) {
        begin_node(sp);
        for (int s = 0; s < 1 + n % 3; ++s) {
            const int d = (n + s) % 4;
            add_spline(sp, d, test::random_cps(rng, d, u(rng), u(rng), 20.f, -2.f, 10.f));
        }
    }
    int empty = 0, clipped = 0;
    RasterScratch scratch;
    NodeMask mask;
    for (std::uint32_t n = 0; n < nodes; ++n) {
        rasterize_node(sp, n, 80, 70, scratch, mask);
        const PixelRect e = node_shape_extent(sp, n, 80, 70);
        // With a limit it may stop early, but says the same about containment.
        const PixelRect limit{20, 15, 60, 50};
        auto inside = [&](const PixelRect& r) {
            return !r.empty() && r.x0 >= limit.x0 && r.y0 >= limit.y0 && r.x1 <= limit.x1 && r.y1 <= limit.y1;
        };
        EXPECT_EQ(inside(node_shape_extent(sp, n, 80, 70, &limit)), inside(e)) << n;
        if (mask.width == 0) {
            EXPECT_TRUE(e.empty()) << n;
            ++empty;
            continue;
        }
        EXPECT_EQ((std::array{e.x0, e.y0, e.x1, e.y1}),
                  (std::array{mask.x0, mask.y0, mask.x0 + mask.width, mask.y0 + mask.height}))
            << "node " << n;
        clipped += e.x0 == 0 || e.y0 == 0 || e.x1 == 80 || e.y1 == 70;
    }
    EXPECT_GT(empty, 5);
    EXPECT_GT(clipped, 50);
}

TEST(Rasterize, NodeWithoutSplinesIsEmpty) {
    Splines sp;
    begin_node(sp);
    RasterScratch scratch;
    NodeMask mask;
    rasterize_node(sp, 0, 16, 16, scratch, mask);
    EXPECT_TRUE(mask.empty());
    EXPECT_EQ(node_bbox(sp, 0, 16, 16).empty(), true);
}

TEST(Rasterize, MalformedOffsetsThrow) {
    Splines sp = one_node(1, {{1, 1, 1}, {5, 5, 1}});
    RasterScratch scratch;
    NodeMask mask;
    EXPECT_THROW(rasterize_node(sp, 3, 16, 16, scratch, mask), spt::Error);
    sp.spline_cp_offset.back() = 99;
    EXPECT_THROW(rasterize_node(sp, 0, 16, 16, scratch, mask), spt::Error);
}

TEST(Rasterize, NodeMaskMatchesNaive) {
    std::mt19937 rng(3);
    Splines sp = one_node(3, test::random_cps(rng, 3, 30.f, 30.f, 20.f, 1.f, 6.f, 3));
    std::vector<std::uint8_t> naive;
    naive_rasterize_node(sp, 0, 64, 64, naive);
    EXPECT_EQ(node_mask(sp, 0, 64, 64), naive);
}

// The front-to-back painter keeps coverage in 64-pixel words: a clip several words wide, with
// discs across word edges and a region that starts inside a word, on every row kernel and
// thread count.
TEST(RenderChannel, WideImagesAndRegionsEqualTheNaivePainter) {
    Channel ch = test::random_channel(5, 300, 300, 40, TreeKind::Max, 0.02);
    const auto naive = naive_render_channel(ch, 300, 40);
    std::vector<RowKernel> kernels = other_row_kernels();
    kernels.push_back(best_row_kernel());
    for (RowKernel k : kernels) {
        UseRowKernel use(k);
        for (int threads : {1, 2, 3}) {
            RenderOptions opt;
            opt.threads = threads;
            EXPECT_EQ(render_channel(ch, 300, 40, opt), naive) << "row kernel " << int(k) << ", " << threads << " threads";
            std::vector<std::uint16_t> region(naive.size(), 0);
            render_region(ch, 300, 40, PixelRect{37, 3, 229, 31}, opt, region.data());
            for (int y = 3; y < 31; ++y)
                for (int x = 37; x < 229; ++x)
                    ASSERT_EQ(region[static_cast<std::size_t>(y) * 300 + x], naive[static_cast<std::size_t>(y) * 300 + x])
                        << "row kernel " << int(k) << " at " << x << "," << y;
        }
    }
}

// Splines running far off the image: every painter (regions, thread counts) and the naive one
// sample them for the image alike, so they still agree.
TEST(RenderChannel, SplinesFarOffTheImageEqualTheNaivePainter) {
    Channel ch = test::random_channel(7, 60, 120, 90, TreeKind::Max, 0.05);
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> far(-4000.f, 4000.f);
    for (std::size_t c = 0; c < ch.splines.x.size(); c += 5) {
        ch.splines.x[c] = far(rng);
        ch.splines.y[c] = far(rng);
    }
    const auto naive = naive_render_channel(ch, 120, 90);
    for (int threads : {1, 2}) {
        RenderOptions opt;
        opt.threads = threads;
        EXPECT_EQ(render_channel(ch, 120, 90, opt), naive) << threads << " threads";
        std::vector<std::uint16_t> region(naive.size(), 0);
        render_region(ch, 120, 90, PixelRect{13, 7, 101, 60}, opt, region.data());
        for (int y = 7; y < 60; ++y)
            for (int x = 13; x < 101; ++x)
                ASSERT_EQ(region[static_cast<std::size_t>(y) * 120 + x], naive[static_cast<std::size_t>(y) * 120 + x])
                    << x << "," << y;
    }
}

// A disc of absurd size (damaged control points) whose rows round by whole units: the row range
// must still hold every row the predicate covers (found by review: a tight [floor, ceil] range
// lost the row at distance R + 1 from a centre 1e16 away).
TEST(RenderChannel, AbsurdDiscsCoverTheRowsTheNaivePainterCovers) {
    Channel ch;
    ch.name = "gray";
    ch.has_splines = true;
    ch.tree.parent = {0, 0};
    ch.tree.level = {100, 102};
    test::begin_node(ch.splines);
    test::begin_node(ch.splines);
    test::add_spline(ch.splines, 0, {{2.f, -1.00000003e16f, 1.00000003e16f}});
    build_children(ch.tree);
    const auto naive = naive_render_channel(ch, 4, 4);
    EXPECT_EQ(naive[1 * 4 + 0], 102);  // row 1 passes the predicate: (1 - y)^2 rounds to R^2
    std::vector<RowKernel> kernels = other_row_kernels();
    kernels.push_back(best_row_kernel());
    for (RowKernel k : kernels) {
        UseRowKernel use(k);
        EXPECT_EQ(render_channel(ch, 4, 4), naive) << "row kernel " << int(k);
    }
}

TEST(RenderChannel, EqualsNaivePainter) {
    for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        Channel ch = test::random_channel(11, 400, 96, 80, kind, 0.02);
        const auto fast = render_channel(ch, 96, 80);
        const auto naive = naive_render_channel(ch, 96, 80);
        EXPECT_EQ(fast, naive);
        for (RowKernel k : other_row_kernels()) {
            UseRowKernel use(k);
            EXPECT_EQ(render_channel(ch, 96, 80), naive) << "row kernel " << int(k);
        }
        // With removed nodes and a node subset.
        ch.removed.assign(ch.tree.size(), 0);
        for (std::size_t n = 0; n < ch.tree.size(); n += 3) ch.removed[n] = 1;
        std::vector<std::uint8_t> subset(ch.tree.size(), 1);
        for (std::size_t n = 0; n < ch.tree.size(); n += 5) subset[n] = 0;
        RenderOptions opt;
        opt.node_subset = subset;
        const auto fast2 = render_channel(ch, 96, 80, opt);
        EXPECT_EQ(fast2, naive_render_channel(ch, 96, 80, opt));
        EXPECT_NE(fast2, fast);
    }
}

TEST(RenderChannel, SplinesRepeatedInParentAndChildStayExact) {
    // The painter rasterizes a spline held bit-identically by a node and its parent once, in
    // whichever node paints later. Chains of copies (1 -> 2 -> 3), copies in two children of
    // one node (1 -> 4, 1 -> 5), a copy repeated within a node, equal and inverted levels,
    // removed nodes and both tree kinds must all still match the naive painter.
    std::mt19937 rng(5);
    const auto a = test::random_cps(rng, 3, 30, 30, 9.f, 1.f, 6.f, 3);
    const auto b = test::random_cps(rng, 2, 50, 40, 9.f, 0.f, 4.f, 2);
    const auto c = test::random_cps(rng, 1, 20, 50, 12.f, 2.f, 3.f, 1);
    for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        Channel ch;
        ch.name = "gray";
        ch.kind = kind;
        ch.has_splines = true;
        ch.tree.parent = {0, 0, 1, 2, 1, 1};
        ch.tree.level = {100, 0, 0, 0, 0, 0};
        begin_node(ch.splines);  // root: no splines
        begin_node(ch.splines);  // 1
        add_spline(ch.splines, 3, a);
        add_spline(ch.splines, 2, b);
        add_spline(ch.splines, 1, c);
        begin_node(ch.splines);  // 2
        add_spline(ch.splines, 3, a);
        add_spline(ch.splines, 3, test::random_cps(rng, 3, 40, 20, 6.f, 1.f, 3.f, 2));
        begin_node(ch.splines);  // 3
        add_spline(ch.splines, 3, a);
        add_spline(ch.splines, 3, a);
        begin_node(ch.splines);  // 4
        add_spline(ch.splines, 2, b);
        begin_node(ch.splines);  // 5
        add_spline(ch.splines, 2, b);
        add_spline(ch.splines, 1, c);
        build_children(ch.tree);
        const std::vector<std::uint16_t> levels = {90, 110, 110, 130, 150};
        for (int trial = 0; trial < 200; ++trial) {
            for (std::size_t n = 1; n < 6; ++n) ch.tree.level[n] = levels[rng() % levels.size()];
            ch.removed.assign(6, 0);
            for (std::size_t n = 1; n < 6; ++n) ch.removed[n] = rng() % 4 == 0;
            ASSERT_EQ(render_channel(ch, 72, 64), naive_render_channel(ch, 72, 64)) << "trial " << trial;
        }
    }
}

TEST(RenderChannel, RepeatedSplinesFlagsExactlyTheEarlierCopies) {
    // Which copies the painter skips: a copy is skipped when a painted parent or child holds the
    // same spline and paints later. The image test above cannot tell a painter that skips
    // nothing (only slower) from this one.
    std::mt19937 rng(9);
    const auto a = test::random_cps(rng, 3, 30, 30, 9.f, 1.f, 6.f, 3);
    const auto b = test::random_cps(rng, 2, 50, 40, 9.f, 0.f, 4.f, 2);
    Channel ch;
    ch.kind = TreeKind::Max;
    ch.has_splines = true;
    ch.tree.parent = {0, 0, 1, 2, 1};
    ch.tree.level = {10, 90, 110, 130, 150};
    begin_node(ch.splines);  // root
    begin_node(ch.splines);  // 1: a, b (splines 0, 1)
    add_spline(ch.splines, 3, a);
    add_spline(ch.splines, 2, b);
    begin_node(ch.splines);  // 2: a, other (2, 3)
    add_spline(ch.splines, 3, a);
    add_spline(ch.splines, 3, test::random_cps(rng, 3, 40, 20, 6.f, 1.f, 3.f, 2));
    begin_node(ch.splines);  // 3: a twice (4, 5)
    add_spline(ch.splines, 3, a);
    add_spline(ch.splines, 3, a);
    begin_node(ch.splines);  // 4: b (6)
    add_spline(ch.splines, 2, b);
    build_children(ch.tree);
    std::vector<std::uint8_t> paints = {0, 1, 1, 1, 1};
    using Flags = std::vector<std::uint8_t>;
    EXPECT_EQ(detail::repeated_splines(ch, paints, 2), (Flags{1, 1, 1, 0, 0, 0, 0}));
    // Node 3 not painted: node 2 keeps its copy of a.
    paints[3] = 0;
    EXPECT_EQ(detail::repeated_splines(ch, paints, 1), (Flags{1, 1, 0, 0, 0, 0, 0}));
    // Levels out of tree order (as after an edit) or equal change nothing: nodes are painted in
    // tree order, so a child always paints after its parent.
    paints[3] = 1;
    for (const std::vector<std::uint16_t>& levels : {std::vector<std::uint16_t>{10, 200, 110, 130, 150},
                                                   std::vector<std::uint16_t>{10, 90, 90, 90, 90}}) {
        ch.tree.level = levels;
        EXPECT_EQ(detail::repeated_splines(ch, paints, 1), (Flags{1, 1, 1, 0, 0, 0, 0}));
    }
}

TEST(RenderChannel, NonMonotoneLevelsStillPainterExact) {
    // Levels not consistent with the tree (e.g. after set-level edits): painter order decides,
    // a covered pixel may go below the root level.
    Channel ch = test::random_channel(5, 300, 64, 64, TreeKind::Max, 0.02);
    std::mt19937 rng(1);
    for (auto& l : ch.tree.level) l = static_cast<std::uint16_t>(rng() % 256);
    EXPECT_EQ(render_channel(ch, 64, 64), naive_render_channel(ch, 64, 64));
    ch.kind = TreeKind::Min;
    EXPECT_EQ(render_channel(ch, 64, 64), naive_render_channel(ch, 64, 64));
}

TEST(RenderChannel, TreeOrder) {
    // Nodes are painted in index order for either kind of tree: node 2 over node 1 where they
    // overlap, whatever their levels.
    Channel ch;
    ch.has_splines = true;
    ch.tree.parent = {0, 0, 0};
    ch.tree.level = {10, 100, 50};
    begin_node(ch.splines);  // root: no splines
    begin_node(ch.splines);
    add_spline(ch.splines, 0, {{10, 10, 4}});
    begin_node(ch.splines);
    add_spline(ch.splines, 0, {{14, 10, 4}});
    for (const TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        ch.kind = kind;
        const auto img = render_channel(ch, 32, 32);
        EXPECT_EQ(img[10 * 32 + 12], 50);  // the overlap: node 2 painted last
        EXPECT_EQ(img[10 * 32 + 7], 100);
        EXPECT_EQ(img[10 * 32 + 17], 50);
        EXPECT_EQ(img[0], 10);
        EXPECT_EQ(img, naive_render_channel(ch, 32, 32));
    }
    // Removing node 2 uncovers node 1.
    ch.removed = {0, 0, 1};
    auto img = render_channel(ch, 32, 32);
    EXPECT_EQ(img[10 * 32 + 12], 100);
    EXPECT_EQ(img[10 * 32 + 17], 10);
    // A child whose level was set below its parent's (an edit) shows its own level, as in the
    // pixel map: painted after its parent.
    ch.removed.clear();
    ch.kind = TreeKind::Max;
    ch.tree.parent = {0, 0, 1};
    ch.tree.level = {10, 100, 30};
    img = render_channel(ch, 32, 32);
    EXPECT_EQ(img[10 * 32 + 17], 30);
    EXPECT_EQ(img[10 * 32 + 12], 30);
    EXPECT_EQ(img[10 * 32 + 7], 100);
}

// Straight splines crossing a small image from a million pixels away on either side (valid
// numbers, absurd geometry): only their parts near the image are sampled, so they render at
// once (sampled whole, they were refused after 40 M samples).
namespace {
// A root at level 10 and node 1 at level 100, without splines yet (their splines start anew).
void start_one_node(Channel& ch) {
    ch.has_splines = true;
    ch.tree.parent = {0, 0};
    ch.tree.level = {10, 100};
    ch.splines = {};
    begin_node(ch.splines);
    begin_node(ch.splines);
}
}  // namespace

TEST(RenderChannel, SplinesFromFarOffTheImageRenderTheirVisiblePart) {
    Channel ch;
    start_one_node(ch);
    for (int k = 0; k < 20; ++k) add_spline(ch.splines, 1, {{-1e6f, 8.0f + k, 1}, {1e6f, 8.0f + k, 1}});
    std::vector<SplinePoint> samples;
    sample_node(ch.splines, 1, kDefaultSampleSpacing, PixelRect{0, 0, 32, 32}, samples);
    EXPECT_LT(samples.size(), 20u * 2000u);
    const auto img = render_channel(ch, 32, 32);
    EXPECT_EQ(img, naive_render_channel(ch, 32, 32));
    for (int y = 0; y < 32; ++y) EXPECT_EQ(img[static_cast<std::size_t>(y) * 32 + 16], y >= 7 && y <= 28 ? 100 : 10) << y;
    // Very long splines (found by review): parts are walked in their own parameter, so the steps
    // stay far above the precision of t; sampled in t, the walk stalled and drew nothing.
    for (const int degree : {1, 3}) {
        start_one_node(ch);
        std::vector<Cp> line;
        for (int i = 0; i <= degree; ++i) line.push_back({-1e17f + 2e17f * static_cast<float>(i) / degree, 8, 1});
        add_spline(ch.splines, degree, line);
        const auto long_line = render_channel(ch, 32, 32);
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x)
                ASSERT_EQ(long_line[static_cast<std::size_t>(y) * 32 + x], y >= 7 && y <= 9 ? 100 : 10) << degree << ": " << x << "," << y;
    }
    // A degree-1 radius peaks at a knot: a part starting off the knots must still sample it
    // (found by review: the disc reaching the image at the peak was lost).
    start_one_node(ch);
    add_spline(ch.splines, 1, {{-1000, 30, 990}, {-1000, 31, 1000}, {-1000, 32, 990}});
    std::size_t painted = 0;
    for (const std::uint16_t v : render_channel(ch, 64, 64)) painted += v == 100;
    EXPECT_EQ(painted, 63u);
    // Discs larger than the spline's pieces all reach the image: nothing to leave out, and the
    // halving must stop early (halving down to the view's size would take 2^40 pieces here).
    start_one_node(ch);
    add_spline(ch.splines, 3, {{-1e30f, 5, 1e30f}, {0, 5e29f, 1e30f}, {3e29f, -1e30f, 1e30f}, {1e30f, 5, 1e30f}});
    EXPECT_EQ(render_channel(ch, 32, 32), std::vector<std::uint16_t>(32 * 32, 100));
}

// A node whose splines zigzag across the image millions of times is still refused as damage in
// bounded time, not sampled until memory runs out.
TEST(RenderChannel, NodesWithFarTooManySamplesAreRefused) {
    Channel ch;
    start_one_node(ch);
    std::vector<Cp> zigzag;
    for (int i = 0; i < 12000; ++i) zigzag.push_back({i % 2 == 0 ? 0.f : 31.f, i % 2 == 0 ? 0.f : 31.f, 0.5f});
    for (int k = 0; k < 9; ++k) add_spline(ch.splines, 1, zigzag);  // ~530 k samples each
    try {
        render_channel(ch, 32, 32);
        FAIL() << "rendered";
    } catch (const spt::Error& e) {
        EXPECT_EQ(e.exit_code, kExitData);
        EXPECT_NE(std::string(e.what()).find("node 1: its splines are far too long for the image"), std::string::npos) << e.what();
    }
}

TEST(RenderChannel, NoSplinesGivesRootLevel) {
    Channel ch;
    ch.tree.parent = {0, 0};
    ch.tree.level = {7, 9};
    const auto img = render_channel(ch, 5, 4);
    EXPECT_EQ(img, std::vector<std::uint16_t>(20, 7));
    ch.has_splines = true;
    ch.splines.node_spline_offset = {0, 0};  // wrong size
    EXPECT_THROW(render_channel(ch, 5, 4), spt::Error);
}

TEST(RenderChannel, ThreadCountIndependent) {
    const Channel ch = test::random_channel(21, 3000, 200, 150, TreeKind::Max, 0.005);
    RenderOptions o1, o2, o3;
    o1.threads = 1;
    o2.threads = 2;
    o3.threads = 3;
    const auto a = render_channel(ch, 200, 150, o1);
    EXPECT_EQ(a, render_channel(ch, 200, 150, o2));
    EXPECT_EQ(a, render_channel(ch, 200, 150, o3));
    o1.interpolate = o2.interpolate = true;
    EXPECT_EQ(render_channel(ch, 200, 150, o1), render_channel(ch, 200, 150, o2));
}

TEST(RenderRegion, OneNodeChangeEqualsFullRender) {
    const int w = 160, h = 120;
    for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        Channel ch = test::random_channel(33, 2000, w, h, kind, 0.01);
        NodeBBoxCache cache = build_bbox_cache(ch.splines, ch.tree.size(), w, h);
        std::vector<std::uint16_t> image = render_channel(ch, w, h);
        std::mt19937 rng(9);
        for (int trial = 0; trial < 20; ++trial) {
            const std::uint32_t node = 1 + static_cast<std::uint32_t>(rng() % (ch.tree.size() - 1));
            RasterScratch scratch;
            NodeMask before, after;
            rasterize_node(ch.splines, node, w, h, scratch, before);
            const std::uint32_t c0 = ch.splines.spline_cp_offset[ch.splines.node_spline_offset[node]];
            const std::uint32_t c1 = ch.splines.spline_cp_offset[ch.splines.node_spline_offset[node + 1]];
            const float dx = static_cast<float>(static_cast<int>(rng() % 21) - 10);
            for (std::uint32_t c = c0; c < c1; ++c) {
                ch.splines.x[c] += dx;
                ch.splines.y[c] -= 3.f;
                ch.splines.r[c] *= 1.3f;
            }
            rasterize_node(ch.splines, node, w, h, scratch, after);
            update_bbox_cache(cache, ch.splines, node, w, h);
            const PixelRect region = unite(PixelRect{before.x0, before.y0, before.x0 + before.width, before.y0 + before.height},
                                           PixelRect{after.x0, after.y0, after.x0 + after.width, after.y0 + after.height});
            render_region(ch, w, h, region, RenderOptions{}, image.data(), &cache);
            ASSERT_EQ(image, render_channel(ch, w, h)) << "trial " << trial;
        }
        // A removal, re-rendered without a cache.
        ch.removed.assign(ch.tree.size(), 0);
        ch.removed[5] = 1;
        render_region(ch, w, h, node_bbox(ch.splines, 5, w, h), RenderOptions{}, image.data());
        EXPECT_EQ(image, render_channel(ch, w, h));
    }
}

TEST(Interpolate, SmoothRampBetweenNestedDiscs) {
    Channel ch;
    ch.has_splines = true;
    ch.kind = TreeKind::Max;
    ch.tree.parent = {0, 0, 1};
    ch.tree.level = {0, 100, 200};
    begin_node(ch.splines);
    begin_node(ch.splines);
    add_spline(ch.splines, 0, {{32, 32, 20}});
    begin_node(ch.splines);
    add_spline(ch.splines, 0, {{32, 32, 6}});
    RenderOptions opt;
    const auto flat = render_channel(ch, 64, 64, opt);
    opt.interpolate = true;
    const auto smooth = render_channel(ch, 64, 64, opt);
    EXPECT_NE(flat, smooth);
    // Along a radius from the border to the centre the value never decreases and spans more
    // distinct values than the flat image's three.
    int prev = -1, distinct = 0;
    for (int x = 0; x <= 32; ++x) {
        const int v = smooth[32 * 64 + x];
        EXPECT_GE(v, prev) << "x " << x;
        distinct += v != prev;
        prev = v;
        EXPECT_GE(v, 0);
        EXPECT_LE(v, 200);
    }
    EXPECT_GT(distinct, 10);
    // Band values lie between the neighbouring midpoints.
    EXPECT_GE(smooth[32 * 64 + 15], 50);
    EXPECT_LE(smooth[32 * 64 + 15], 150);
}

TEST(Overlay, HighlightPaintsOnlyTheShape) {
    Splines sp;
    begin_node(sp);  // the root, without splines
    begin_node(sp);
    add_spline(sp, 1, {{10, 10, 2}, {30, 20, 3}});
    const int w = 40, h = 32;
    std::vector<std::uint16_t> gray(static_cast<std::size_t>(w) * h, 80);
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
    gray_to_rgb8(gray.data(), w, h, 8, rgb.data());
    EXPECT_EQ(rgb[0], 80);
    std::vector<std::uint8_t> whole(rgb);
    const std::vector<std::uint32_t> root{0};
    highlight_nodes(sp, root, w, h, whole.data());  // the root's shape is the whole image
    for (std::size_t p = 0; p < whole.size(); p += 3) ASSERT_EQ(whole[p], 255);
    const std::vector<std::uint32_t> sel{1};
    highlight_nodes(sp, sel, w, h, rgb.data());
    const auto mask = node_mask(sp, 1, w, h);
    for (std::size_t p = 0; p < mask.size(); ++p) {
        if (mask[p] != 0) {
            ASSERT_EQ(rgb[3 * p], 255);
            ASSERT_EQ(rgb[3 * p + 1], 0);
        } else {
            ASSERT_EQ(rgb[3 * p], 80);
        }
    }
    std::vector<std::uint8_t> half(static_cast<std::size_t>(w) * h * 3, 0);
    highlight_nodes(sp, sel, w, h, half.data(), Rgb8{255, 0, 0}, 0.5);
    EXPECT_EQ(half[(10 * w + 10) * 3], 128);
}

TEST(Overlay, SplinesAndControlPointsByDegree) {
    Splines sp;
    begin_node(sp);
    add_spline(sp, 2, {{5, 5, 1}, {20, 5, 1}, {20, 20, 1}});
    add_spline(sp, 0, {{30, 30, 1}});
    const int w = 40, h = 40;
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3, 0);
    const std::vector<std::uint32_t> sel{0};
    overlay_splines(sp, sel, w, h, rgb.data());
    const Rgb8 green = degree_color(2);
    EXPECT_EQ(rgb[(5 * w + 5) * 3 + 1], green.g);  // curve starts at the first CP
    std::size_t drawn = 0;
    for (std::size_t p = 0; p < rgb.size() / 3; ++p) drawn += rgb[3 * p + 1] == green.g;
    EXPECT_GT(drawn, 20u);
    overlay_control_points(sp, sel, w, h, rgb.data(), 1);
    const Rgb8 gray = degree_color(0);
    EXPECT_EQ(rgb[(31 * w + 31) * 3], gray.r);  // 3x3 square around (30, 30)
    EXPECT_EQ(rgb[(29 * w + 29) * 3], gray.r);
    EXPECT_EQ(rgb[(32 * w + 32) * 3], 0);
    EXPECT_EQ(rgb[(6 * w + 21) * 3 + 1], green.g);
}

TEST(SampleSpline, InteriorSamplesLieOnTheSpline) {
    // x(t) is monotone here, so each sample's t can be recovered by bisection on x and its y, r
    // compared with evaluate_spline.
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> u(-5.f, 5.f);
    for (int d = 1; d <= 3; ++d) {
        std::vector<float> x, y, r;
        for (int i = 0; i < 7; ++i) {
            x.push_back(12.f * static_cast<float>(i));
            y.push_back(u(rng));
            r.push_back(3.f + u(rng) * 0.4f);
        }
        std::vector<SplinePoint> s;
        sample_spline(d, x.data(), y.data(), r.data(), 7, 0.5, s);
        EXPECT_LT(s.size(), 2u * 72u * 2u);  // not grossly oversampled (length >= 72)
        for (const SplinePoint& p : s) {
            double lo = 0, hi = 1;
            for (int it = 0; it < 100; ++it) {
                const double mid = 0.5 * (lo + hi);
                (evaluate_spline(d, x.data(), y.data(), r.data(), 7, mid).x < p.x ? lo : hi) = mid;
            }
            const SplinePoint e = evaluate_spline(d, x.data(), y.data(), r.data(), 7, 0.5 * (lo + hi));
            ASSERT_NEAR(e.y, p.y, 1e-6);
            ASSERT_NEAR(e.r, p.r, 1e-6);
        }
    }
}

TEST(Rasterize, HostileValuesAreSafe) {
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    Splines sp;
    begin_node(sp);
    add_spline(sp, 2, {{nan, 3, 1}, {4, 4, 2}, {5, 5, 1}});
    begin_node(sp);
    add_spline(sp, 1, {{-1e30f, 5, 3}, {1e30f, 5, 3}});
    begin_node(sp);
    add_spline(sp, 0, {{10, 10, 1e20f}, {inf, 1, 1}, {5, 5, -inf}});
    begin_node(sp);
    add_spline(sp, 3, {{3e9f, -3e9f, 2}, {8, 8, 4}, {9, 9, 1}, {-2e9f, 4e9f, 1}});
    for (std::uint32_t n = 0; n < 4; ++n) {
        expect_matches_naive(sp, n, 24, 20);
        (void)node_bbox(sp, n, 24, 20);
    }
}

TEST(Rasterize, ThickSplinesMatchNaive) {
    // Thick, wiggly splines of every degree (the neighbour culling of disc rows matters most
    // here), plus repeated and nearly coincident control points.
    std::mt19937 rng(77);
    std::uniform_real_distribution<float> u(0.f, 120.f);
    Splines sp;
    const int nodes = 120;
    for (int n = 0; n < nodes; ++n) {
        begin_node(sp);
        const int d = n % 4;
        const float step = n % 3 == 0 ? 4.f : 25.f;
        auto cps = test::random_cps(rng, d, u(rng), u(rng), step, n % 5 == 0 ? 0.f : 6.f, n % 2 ? 45.f : 15.f, 2 + n % 6);
        if (n % 7 == 0 && cps.size() > 2) cps[1] = cps[0];
        if (n % 11 == 0 && cps.size() > 2) cps[2] = {cps[1].x + 1e-4f, cps[1].y, cps[1].r};
        add_spline(sp, d, cps);
        if (n % 4 == 1) add_spline(sp, 1, {{cps.back().x, cps.back().y, cps.back().r}, {u(rng), u(rng), 20.f}});
    }
    for (int n = 0; n < nodes; ++n) expect_matches_naive(sp, static_cast<std::uint32_t>(n), 128, 112);
}

TEST(CoveringNode, PaintedMatchesTheRenderDeepestTheDepthRule) {
    const int w = 48, h = 40;
    for (TreeKind kind : {TreeKind::Max, TreeKind::Min}) {
        Channel ch = test::random_channel(21, 150, w, h, kind, 0.02);
        const std::size_t n = ch.tree.size();
        ch.tree.depth.assign(n, 0);
        for (std::size_t v = 1; v < n; ++v) ch.tree.depth[v] = ch.tree.depth[ch.tree.parent[v]] + 1;
        ch.removed.assign(n, 0);
        for (std::size_t v = 2; v < n; v += 4) ch.removed[v] = 1;
        const auto image = render_channel(ch, w, h);
        std::vector<std::vector<std::uint8_t>> masks(n);
        for (std::uint32_t v = 1; v < n; ++v) naive_rasterize_node(ch.splines, v, w, h, masks[v]);
        const NodeBBoxCache cache = build_bbox_cache(ch.splines, n, w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t p = static_cast<std::size_t>(y) * w + x;
                const std::uint32_t painted = covering_node(ch, w, h, x, y, CoverRule::Painted);
                ASSERT_EQ(ch.tree.level[painted], image[p]) << x << "," << y;
                ASSERT_EQ(covering_node(ch, w, h, x, y, CoverRule::Painted, &cache.box), painted);
                std::uint32_t deepest = 0;  // brute force over the naive masks, removed nodes included
                for (std::uint32_t v = 1; v < n; ++v)
                    if (masks[v][p] != 0 && (deepest == 0 || ch.tree.depth[v] >= ch.tree.depth[deepest])) deepest = v;
                ASSERT_EQ(covering_node(ch, w, h, x, y, CoverRule::Deepest), deepest) << x << "," << y;
            }
        EXPECT_EQ(covering_node(ch, w, h, -1, 3, CoverRule::Painted), 0u);
        EXPECT_EQ(covering_node(ch, w, h, 3, h, CoverRule::Deepest), 0u);
    }
}

TEST(RenderDocument, AContainerWithoutChannelsHasNothingToRender) {
    // The format allows no channels (pack writes such files): the image writer read planes[0] of
    // none (a crash in edit --render).
    Document doc;
    doc.width = 8;
    doc.height = 8;
    try {
        render_document(doc, RenderOptions{});
        FAIL() << "rendered a document without channels";
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code, kExitData);
        EXPECT_NE(std::string(e.what()).find("no channels: nothing to render"), std::string::npos) << e.what();
    }
    PlaneImage none;
    none.width = none.height = 8;
    int channels = 0;
    EXPECT_THROW((void)planes_to_interleaved(none, &channels), Error);
}

TEST(RenderDocument, OnlyThePlanesAnImageHoldsAreRendered) {
    // Up to 255 channels are allowed; an image file gets Y Cb Cr (as RGB) and a last A.
    Document doc;
    doc.width = 48;
    doc.height = 40;
    for (const char* name : {"Y", "Cb", "Cr", "Extra", "A"}) {
        Channel ch = test::random_channel(7, 60, 48, 40, TreeKind::Max, 0.02);
        ch.name = name;
        doc.channels.push_back(std::move(ch));
    }
    const PlaneImage planes = render_document(doc, RenderOptions{});
    ASSERT_EQ(planes.planes.size(), 5u);
    for (std::size_t i = 0; i < 5; ++i) {
        SCOPED_TRACE(planes.names[i]);
        if (i == 3) {
            EXPECT_TRUE(planes.planes[i].empty());
        } else {
            EXPECT_EQ(planes.planes[i], render_channel(doc.channels[i], 48, 40));
        }
    }
    int channels = 0;
    EXPECT_EQ(planes_to_interleaved(planes, &channels).size(), 48u * 40u * 4u);
    EXPECT_EQ(channels, 4);
    EXPECT_FALSE(plane_is_written({"L", "A", "X"}, 1));
    EXPECT_TRUE(plane_is_written({"L", "A", "X", "A"}, 3));
}

TEST(RenderDocument, AContainerOfNoPixelsIsDataNotAnOutputError) {
    // The format allows a 0xN image, which no image file holds: the write failed blaming the
    // output (exit 73).
    Document doc;
    doc.width = 0;
    doc.height = 64;
    try {
        render_document(doc, RenderOptions{});
        FAIL() << "rendered a 0x64 document";
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code, kExitData);
        EXPECT_NE(std::string(e.what()).find("0x64 pixels: nothing to render"), std::string::npos) << e.what();
    }
}

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "shapes.hpp"
#include "spt/errors.hpp"
#include "spt/skeleton.hpp"

using namespace spt;
using namespace spt::test;

namespace {

BranchList run(const Shape& s, double sigma = 1.0, double floor_imp = 2.0, double min_frag = 0) {
    SkeletonParams p;
    p.saliency = sigma;
    p.importance_floor = floor_imp;
    p.min_fragment_px = min_frag;
    SkeletonScratch scratch;
    BranchList out;
    skeletonize_shape(s.view(), p, scratch, out);
    return out;
}

// The skeletonize stage's settings: boundary pixels (r = 0) kept, image-relative min fragment.
BranchList run_stage(const Shape& s, double min_frag = 25.6) {
    SkeletonParams p;
    p.min_fragment_px = min_frag;
    p.keep_zero_radius = true;
    SkeletonScratch scratch;
    BranchList out;
    skeletonize_shape(s.view(), p, scratch, out);
    return out;
}

std::size_t branch_len(const BranchList& b, std::size_t i) {
    return b.branch_point_offset[i + 1] - b.branch_point_offset[i];
}

// Consecutive points of every branch are 8-adjacent, offsets are consistent.
void expect_well_formed(const BranchList& b) {
    ASSERT_FALSE(b.branch_point_offset.empty());
    EXPECT_EQ(b.branch_point_offset.front(), 0u);
    EXPECT_EQ(b.branch_point_offset.back(), b.x.size());
    EXPECT_EQ(b.x.size(), b.y.size());
    EXPECT_EQ(b.x.size(), b.r.size());
    for (std::size_t i = 0; i + 1 < b.branch_point_offset.size(); ++i) {
        const auto s = b.branch_point_offset[i], e = b.branch_point_offset[i + 1];
        EXPECT_LT(s, e) << "empty branch " << i;
        for (auto k = s; k + 1 < e; ++k) {
            // 8-adjacent pixels, each possibly moved by half a pixel (even-width parts).
            EXPECT_LE(std::fabs(b.x[k + 1] - b.x[k]), 2.f);
            EXPECT_LE(std::fabs(b.y[k + 1] - b.y[k]), 2.f);
            EXPECT_FALSE(b.x[k + 1] == b.x[k] && b.y[k + 1] == b.y[k]);
        }
    }
    for (float r : b.r) EXPECT_GE(r, 0.f);
}

double nearest_point(const BranchList& b, double x, double y) {
    double best = 1e30;
    for (std::size_t i = 0; i < b.x.size(); ++i) best = std::min(best, std::hypot(b.x[i] - x, b.y[i] - y));
    return best;
}

}  // namespace

TEST(Skeleton, EmptyShapeGivesNothing) {
    Shape s(10, 10);
    const auto b = run(s);
    EXPECT_EQ(b.branch_count(), 0u);
    SkeletonScratch scratch;
    BranchList out;
    skeletonize_shape(ShapeView{nullptr, 0, 0, 0, 0}, SkeletonParams{}, scratch, out);
    EXPECT_EQ(out.branch_count(), 0u);
}

TEST(Skeleton, RejectsInvalidInput) {
    SkeletonScratch scratch;
    BranchList out;
    EXPECT_THROW(skeletonize_shape(ShapeView{nullptr, 3, 3, 0, 0}, SkeletonParams{}, scratch, out), spt::Error);
    std::uint8_t px = 1;
    EXPECT_THROW(skeletonize_shape(ShapeView{&px, -1, 1, 0, 0}, SkeletonParams{}, scratch, out), spt::Error);
}

TEST(Skeleton, SinglePixelFallsBackToOneDisc) {
    Shape s(3, 3, 7, 9);
    s.at(1, 1) = 1;
    auto b = run(s);
    ASSERT_EQ(b.branch_count(), 1u);
    EXPECT_EQ(b.x[0], 8.f);
    EXPECT_EQ(b.y[0], 10.f);
    // A boundary pixel: r = 0, the rebuilt disc (r + 0.5)^2 = 1 - 0.75 covers exactly this pixel.
    EXPECT_NEAR(b.r[0], 0.0, 1e-6);
    SkeletonParams p;
    p.fallback_point = false;
    SkeletonScratch scratch;
    BranchList out;
    skeletonize_shape(s.view(), p, scratch, out);
    EXPECT_EQ(out.branch_count(), 0u);
}

TEST(Skeleton, DiscSkeletonIsNearCentreWithDiscRadius) {
    // Reference-like settings (importance > 3, tiny fragments dropped): digital discs have
    // pixel-scale corners whose genuine medial branches these settings remove.
    for (double R : {12.0, 25.0, 40.0}) {
        const Shape s = disc_shape(R);
        const auto b = run(s, 1.0, 3.0, 5.0);
        expect_well_formed(b);
        ASSERT_GE(b.branch_count(), 1u);
        EXPECT_LE(b.branch_count(), 3u) << "R=" << R;
        const double c = s.w / 2;
        float rmax = 0;
        for (std::size_t i = 0; i < b.x.size(); ++i) {
            EXPECT_LE(std::hypot(b.x[i] - s.ox - c, b.y[i] - s.oy - c), 2.5) << "R=" << R;
            rmax = std::max(rmax, b.r[i]);
        }
        // With the default floor the digital corners add short shallow branches; every deep
        // point is still at the centre.
        const auto d = run(s, 1.0);
        for (std::size_t i = 0; i < d.x.size(); ++i)
            if (d.r[i] > R / 2) {
                EXPECT_LE(std::hypot(d.x[i] - s.ox - c, d.y[i] - s.oy - c), 2.5) << "R=" << R;
            }
        // Rebuilt disc radius r + 0.5 equals the disc radius within half a pixel.
        EXPECT_NEAR(rmax + 0.5, R, 0.5) << "R=" << R;
        EXPECT_LE(b.x.size(), 12u);
        EXPECT_GE(overlap(s, b).iou, 0.999) << "R=" << R;
    }
}

TEST(Skeleton, RectangleSpineAndCornerBranches) {
    const Shape s = rect_shape(80, 21);  // rows 1..21 -> centre row 11
    // High saliency: just the spine.
    {
        const auto b = run(s, 3.0, 2.0, 5.0);  // tiny corner fragments dropped
        expect_well_formed(b);
        ASSERT_EQ(b.branch_count(), 1u);
        for (std::size_t i = 0; i < b.x.size(); ++i) {
            EXPECT_NEAR(b.y[i] - s.oy, 11.0, 1.0);
            EXPECT_NEAR(b.r[i] + 0.5, 11.0, 0.5);  // nearest outside row is 11 away
        }
        const auto [mn, mx] = std::minmax_element(b.x.begin(), b.x.end());
        EXPECT_GE(*mx - *mn, 80 - 21 - 4);  // spine spans the long axis minus the corner wedges
        EXPECT_LE(*mx - *mn, 80);
    }
    // Low saliency: spine plus four corner branches reaching close to the corners.
    {
        const auto b = run(s, 1.0);
        expect_well_formed(b);
        EXPECT_GE(b.branch_count(), 5u);
        const double x0 = s.ox + 1, x1 = s.ox + 80, y0 = s.oy + 1, y1 = s.oy + 21;
        for (auto [cx, cy] : {std::pair{x0, y0}, {x1, y0}, {x0, y1}, {x1, y1}})
            EXPECT_LE(nearest_point(b, cx, cy), 5.0) << cx << "," << cy;
    }
}

TEST(Skeleton, AnnulusGivesOneClosedLoop) {
    const Shape s = annulus_shape(30, 15);
    const auto b = run(s, 1.0, 3.0, 5.0);  // small boundary-noise fragments dropped
    expect_well_formed(b);
    ASSERT_EQ(b.branch_count(), 1u);
    const auto n = branch_len(b, 0);
    ASSERT_GT(n, 50u);
    EXPECT_EQ(b.x[0], b.x[n - 1]);
    EXPECT_EQ(b.y[0], b.y[n - 1]);
    const double c = s.w / 2;
    for (std::size_t i = 0; i < n; ++i) {
        EXPECT_NEAR(std::hypot(b.x[i] - c, b.y[i] - c), 22.5, 1.5);
        EXPECT_NEAR(b.r[i] + 0.5, 7.5, 1.01);
    }
}

TEST(Skeleton, TwoBlobsInOneCrop) {
    Shape s(80, 40, 3, 4);
    add_disc(s, 15, 20, 10);
    add_disc(s, 60, 20, 12);
    const auto b = run(s);
    expect_well_formed(b);
    ASSERT_GE(b.branch_count(), 2u);
    EXPECT_LE(nearest_point(b, 3 + 15, 4 + 20), 2.5);
    EXPECT_LE(nearest_point(b, 3 + 60, 4 + 20), 2.5);
    EXPECT_GE(overlap(s, b).iou, 0.97);
}

TEST(Skeleton, ShapeTouchingCropEdge) {
    // A band filling the crop horizontally: outside the crop counts as outside.
    Shape s(50, 15, 0, 0);
    add_rect(s, 0, 0, 49, 14);
    const auto b = run(s, 2.0, 2.0, 5.0);
    expect_well_formed(b);
    ASSERT_GE(b.branch_count(), 1u);
    float rmax = 0;
    std::size_t spine = 0;
    for (std::size_t i = 0; i < b.x.size(); ++i) {
        if (b.r[i] > 7.0) {  // deep points: the spine, not the corner branches
            EXPECT_NEAR(b.y[i], 7.0, 0.01);
            ++spine;
        }
        rmax = std::max(rmax, b.r[i]);
    }
    EXPECT_GE(spine, 50u - 15u);
    // Nearest outside rows are -1 and 15: (r + 0.5)^2 = 8^2 - 0.75.
    EXPECT_NEAR((rmax + 0.5) * (rmax + 0.5), 63.25, 1e-3);
    const auto o = overlap(s, run(s, 1.0));
    EXPECT_GE(o.iou, 0.98);
}

TEST(Skeleton, JunctionPixelsAreSharedByIncidentBranches) {
    const Shape s = rect_shape(80, 21);
    const auto b = run(s, 1.0);
    ASSERT_GE(b.branch_count(), 3u);
    // Every branch end that is not an end point of the skeleton is the end of another branch too.
    std::vector<std::pair<float, float>> ends;
    for (std::size_t i = 0; i < b.branch_count(); ++i) {
        const auto s0 = b.branch_point_offset[i], e = b.branch_point_offset[i + 1] - 1;
        ends.emplace_back(b.x[s0], b.y[s0]);
        ends.emplace_back(b.x[e], b.y[e]);
    }
    int shared = 0;
    for (std::size_t i = 0; i < ends.size(); ++i)
        if (std::count(ends.begin(), ends.end(), ends[i]) >= 2) ++shared;
    EXPECT_GE(shared, 6);  // two junctions of degree >= 3
}

TEST(Skeleton, DeterministicAndScratchReuse) {
    SkeletonParams p;
    SkeletonScratch scratch;
    const Shape a = star_shape(5, 40, 15), c = rect_shape(30, 9), d = annulus_shape(20, 8);
    BranchList first, second;
    for (const Shape* s : {&a, &c, &d}) skeletonize_shape(s->view(), p, scratch, first);
    for (const Shape* s : {&d, &a, &c}) {
        BranchList tmp;
        SkeletonScratch fresh;
        skeletonize_shape(s->view(), p, fresh, tmp);
        (void)tmp;
    }
    for (const Shape* s : {&a, &c, &d}) skeletonize_shape(s->view(), p, scratch, second);
    EXPECT_EQ(first.branch_point_offset, second.branch_point_offset);
    EXPECT_EQ(first.x, second.x);
    EXPECT_EQ(first.y, second.y);
    EXPECT_EQ(first.r, second.r);
}

TEST(Skeleton, SmallFragmentsAreDropped) {
    Shape s(80, 40);
    add_disc(s, 15, 20, 3.5);
    add_rect(s, 35, 5, 75, 35);
    const auto all = run(s, 1.0, 3.0);
    const auto big = run(s, 1.0, 3.0, 10.0);
    EXPECT_LT(nearest_point(all, 15, 20), 2.5);
    EXPECT_GT(nearest_point(big, 15, 20), 10.0);  // the disc's tiny skeleton is gone
    EXPECT_LT(nearest_point(big, 55, 20), 2.5);
}

struct CoverageCase {
    const char* name;
    Shape shape;
};

std::vector<CoverageCase> coverage_cases() {
    std::vector<CoverageCase> c;
    c.push_back({"disc", disc_shape(20)});
    c.push_back({"rect", rect_shape(70, 25)});
    c.push_back({"annulus", annulus_shape(30, 14)});
    c.push_back({"L", l_shape()});
    c.push_back({"star", star_shape(5, 40, 16)});
    return c;
}

TEST(Skeleton, CoverageAtDefaultSaliency) {
    for (const auto& cc : coverage_cases()) {
        const auto b = run(cc.shape, 1.0);
        expect_well_formed(b);
        const auto o = overlap(cc.shape, b);
        EXPECT_GE(o.coverage, 0.98) << cc.name;
        EXPECT_GE(o.iou, 0.98) << cc.name;
    }
}

TEST(Skeleton, EvenWidthBarIsCoveredByHalfPixelSkeleton) {
    // A one-pixel skeleton on pixel centres cannot sit in the middle of an even-width bar: the
    // points move half a pixel onto the medial line and their discs cover both halves.
    for (int h : {2, 4, 20}) {
        const Shape s = rect_shape(80, h);
        const auto b = run_stage(s, 0);
        expect_well_formed(b);
        const auto o = overlap(s, b);
        EXPECT_GE(o.coverage, 0.98) << "h=" << h;
        EXPECT_GE(o.iou, 0.98) << "h=" << h;
        std::size_t half = 0;
        for (float y : b.y) half += y != std::floor(y);
        EXPECT_GT(half, 40u) << "h=" << h;
    }
}

TEST(Skeleton, OnePixelLinesGetASkeleton) {
    // Horizontal, vertical and diagonal 1-px lines (e.g. thin tripod legs): every pixel is boundary
    // (r = 0), the collapsed boundary across the line gives the importance.
    Shape s(60, 60, 4, 4);
    for (int x = 3; x < 50; ++x) s.at(x, 5) = 1;
    for (int y = 10; y < 55; ++y) s.at(5, y) = 1;
    for (int k = 0; k < 40; ++k) s.at(12 + k, 12 + k) = 1;
    const auto b = run_stage(s);
    expect_well_formed(b);
    const auto o = overlap(s, b);
    EXPECT_GE(o.coverage, 0.97);
    EXPECT_GE(o.iou, 0.97);
    EXPECT_LE(b.branch_count(), 3u);
    for (float r : b.r) EXPECT_NEAR(r, 0.0, 1e-6);
}

TEST(Skeleton, TwoPixelBarGetsOneHalfPixelBranch) {
    Shape s(70, 8, 0, 0);
    add_rect(s, 2, 3, 60, 4);
    const auto b = run_stage(s);
    expect_well_formed(b);
    ASSERT_EQ(b.branch_count(), 1u);
    const auto o = overlap(s, b);
    EXPECT_GE(o.coverage, 0.97);
    EXPECT_EQ(o.iou, o.coverage);  // nothing outside
    for (float y : b.y) EXPECT_EQ(y, 3.5f);
}

TEST(Skeleton, SpurPruningKeepsCoverage) {
    // A jagged boundary (1-px teeth on a wide bar) grows short spurs. Pruning removes the spurs
    // whose discs add nothing: far fewer branches, the same coverage within a few pixels.
    Shape s(100, 30, 0, 0);
    add_rect(s, 2, 5, 97, 24);
    for (int x = 4; x < 96; x += 3) s.at(x, 4) = 1, s.at(x + 1, 25) = 1;
    SkeletonParams p;
    p.spur_max_loss = -1;
    SkeletonScratch scratch;
    BranchList raw, pruned;
    skeletonize_shape(s.view(), p, scratch, raw);
    p.spur_max_loss = 1;
    skeletonize_shape(s.view(), p, scratch, pruned);
    expect_well_formed(pruned);
    EXPECT_LT(pruned.branch_count(), raw.branch_count());
    const auto a = overlap(s, raw), c = overlap(s, pruned);
    const double lost = (a.coverage - c.coverage) * static_cast<double>(s.count());
    EXPECT_LE(lost, static_cast<double>(raw.branch_count() - pruned.branch_count()) + 0.5);
    EXPECT_GE(c.iou, 0.97);
}

TEST(Skeleton, ShortPartsOfSmallShapesSurviveImageRelativeFragmentFilter) {
    // Two blobs joined by nothing: with an image-relative min fragment of 25 px only the deepest
    // fragment would survive; the node-relative threshold keeps both.
    Shape s(40, 20, 0, 0);
    add_disc(s, 9, 10, 5);
    add_disc(s, 28, 10, 4);
    const auto b = run_stage(s);
    EXPECT_LE(nearest_point(b, 9, 10), 1.5);
    EXPECT_LE(nearest_point(b, 28, 10), 1.5);
    EXPECT_GE(overlap(s, b).iou, 0.95);
}

TEST(Skeleton, CoverageAtLowSaliency) {
    for (const auto& cc : coverage_cases()) {
        const auto b = run(cc.shape, 0.2);
        expect_well_formed(b);
        const auto o = overlap(cc.shape, b);
        EXPECT_GE(o.coverage, 0.995) << cc.name;
        EXPECT_GE(o.iou, 0.995) << cc.name;
    }
}

// spt_augment: the counter-based randomness and the perturbation's contract.
#include <cmath>

#include <gtest/gtest.h>

#include "spt/augment.hpp"
#include "spt/errors.hpp"

namespace {

// Three nodes: root (one spline), node 1 (two splines sharing an end point), node 2 (one spline).
spt::Splines sample_splines() {
    spt::Splines s;
    s.node_spline_offset = {0, 1, 3, 4};
    s.degree = {1, 3, 3, 2};
    s.spline_cp_offset = {0, 2, 6, 10, 13};
    s.x = {0, 50, 10, 20, 30, 40, 40, 45, 50, 60, 70, 75, 80};
    s.y = {0, 50, 10, 12, 14, 16, 16, 20, 24, 28, 70, 72, 74};
    s.r = {5, 5, 3, 3, 3, 3, 3, 2, 2, 2, 4, 4, 4};
    return s;
}

TEST(AugmentRng, SplitmixKnownValues) {
    // Reference values of the splitmix64 generator seeded with 0 (state += golden gamma, then mix).
    EXPECT_EQ(spt::splitmix64(0), 0xe220a8397b1dcdafull);
    EXPECT_EQ(spt::splitmix64(0x9e3779b97f4a7c15ull), 0x6e789e6aa1b965f4ull);
}

TEST(AugmentRng, StandardNormalMoments) {
    const int n = 200000;
    double sum = 0, sum2 = 0, sum3 = 0;
    int beyond3 = 0;
    for (int i = 0; i < n; ++i) {
        const double z = spt::standard_normal(spt::mix_key(12345, std::uint64_t(i)));
        ASSERT_TRUE(std::isfinite(z));
        sum += z, sum2 += z * z, sum3 += z * z * z;
        beyond3 += std::abs(z) > 3;
    }
    EXPECT_NEAR(sum / n, 0.0, 0.01);
    EXPECT_NEAR(sum2 / n, 1.0, 0.015);
    EXPECT_NEAR(sum3 / n, 0.0, 0.03);
    EXPECT_NEAR(double(beyond3) / n, 0.0027, 0.0008);
    for (int i = 0; i < 1000; ++i) {
        const double u = spt::uniform_open01(std::uint64_t(i));
        EXPECT_GT(u, 0.0);
        EXPECT_LT(u, 1.0);
    }
}

TEST(AugmentRng, DrawFollowsThePaperStatement) {
    spt::PerturbParams p;  // paper: mean (min+max)/2, sigma max-min
    const spt::PerturbRange r{0.75, 1.5};
    double sum = 0, sum2 = 0;
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        const double v = spt::draw(r, p, spt::mix_key(7, std::uint64_t(i)));
        sum += v, sum2 += v * v;
    }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_NEAR(mean, 1.125, 0.01);
    EXPECT_NEAR(sd, 0.75, 0.01);
    p.clamp = true;
    for (int i = 0; i < 1000; ++i) {
        const double v = spt::draw(r, p, spt::mix_key(7, std::uint64_t(i)));
        EXPECT_GE(v, 0.75);
        EXPECT_LE(v, 1.5);
    }
}

TEST(Augment, IdentityRangesLeaveTheSplinesUnchanged) {
    spt::Splines s = sample_splines();
    const spt::Splines before = s;
    spt::PerturbParams p;
    p.displacement = {0, 0};
    p.radius_scale = {1, 1};
    p.rotation = {0, 0};
    p.scale = {1, 1};
    spt::perturb_splines(s, 3, {}, p, 99, 100, 100);
    EXPECT_EQ(s.x, before.x);
    EXPECT_EQ(s.y, before.y);
    EXPECT_EQ(s.r, before.r);
}

TEST(Augment, RootUntouchedSelectedMovedSharedPointsTogether) {
    spt::Splines s = sample_splines();
    const spt::Splines before = s;
    spt::PerturbParams p;
    p.sigma_factor = 1.0 / 6.0;
    spt::perturb_splines(s, 3, {}, p, 1, 100, 100);
    for (int i = 0; i < 2; ++i) {  // root
        EXPECT_EQ(s.x[i], before.x[i]);
        EXPECT_EQ(s.r[i], before.r[i]);
    }
    for (int i = 2; i < 13; ++i) EXPECT_NE(s.x[i], before.x[i]) << i;
    // Shared end point of node 1's two splines (cp 5 and cp 6): still one point.
    EXPECT_EQ(s.x[5], s.x[6]);
    EXPECT_EQ(s.y[5], s.y[6]);
    EXPECT_EQ(s.r[5], s.r[6]);
    for (float r : s.r) EXPECT_GE(r, 0.0f);
}

TEST(Augment, SameSeedSameResultOtherSeedOtherResult) {
    spt::PerturbParams p;
    p.sigma_factor = 0.1;
    spt::Splines a = sample_splines(), b = sample_splines(), c = sample_splines();
    spt::perturb_splines(a, 3, {}, p, 5, 100, 100);
    spt::perturb_splines(b, 3, {}, p, 5, 100, 100);
    spt::perturb_splines(c, 3, {}, p, 6, 100, 100);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.r, b.r);
    EXPECT_NE(a.x, c.x);
}

TEST(Augment, NodeSelection) {
    spt::Splines s = sample_splines();
    const spt::Splines before = s;
    spt::PerturbParams p;
    p.sigma_factor = 0.1;
    const std::vector<std::uint8_t> only2 = {0, 0, 1};
    spt::perturb_splines(s, 3, only2, p, 3, 100, 100);
    for (int i = 0; i < 10; ++i) EXPECT_EQ(s.x[i], before.x[i]);
    for (int i = 10; i < 13; ++i) EXPECT_NE(s.x[i], before.x[i]);
}

TEST(Augment, RotationAndScaleAreAboutTheNodeCentroid) {
    // Only rotation, by exactly 90 degrees (sigma 0): node 2's CPs turn about their centroid.
    spt::Splines s = sample_splines();
    spt::PerturbParams p;
    p.displacement = {0, 0};
    p.radius_scale = {1, 1};
    p.rotation = {90, 90};
    p.scale = {2, 2};
    spt::perturb_splines(s, 3, std::vector<std::uint8_t>{0, 0, 1}, p, 0, 100, 100);
    // centroid of (70,70), (75,72), (80,74) = (75,72); (70,70) - c = (-5,-2) -> rot90 (2,-5) -> x2 (4,-10)
    EXPECT_NEAR(s.x[10], 79.0, 1e-4);
    EXPECT_NEAR(s.y[10], 62.0, 1e-4);
    EXPECT_NEAR(s.x[11], 75.0, 1e-4);
    EXPECT_NEAR(s.y[11], 72.0, 1e-4);
}

TEST(Augment, BadParametersAndOffsets) {
    spt::Splines s = sample_splines();
    spt::PerturbParams p;
    p.scale = {2, 1};
    EXPECT_THROW(spt::perturb_splines(s, 3, {}, p, 0, 10, 10), spt::Error);
    p = {};
    p.sigma_factor = -1;
    EXPECT_THROW(spt::perturb_splines(s, 3, {}, p, 0, 10, 10), spt::Error);
    p = {};
    s.spline_cp_offset.back() = 99;
    EXPECT_THROW(spt::perturb_splines(s, 3, {}, p, 0, 10, 10), spt::Error);
}

TEST(Augment, DocumentNodeIdsChecked) {
    spt::Document doc;
    doc.width = doc.height = 100;
    doc.channels.resize(1);
    doc.channels[0].name = "gray";
    doc.channels[0].tree.parent = {0, 0, 0};
    doc.channels[0].has_splines = true;
    doc.channels[0].splines = sample_splines();
    const std::vector<std::uint32_t> bad = {3};
    EXPECT_THROW(spt::perturb_document(doc, {}, 0, bad), spt::Error);
    EXPECT_THROW(spt::perturb_document(doc, {}, 0, {}, "Y"), spt::Error);
    spt::perturb_document(doc, {}, 0, {}, "gray");
}

}  // namespace

namespace {

TEST(AugmentCoherent, FieldIsStandardNormalAndSmooth) {
    const int n = 40000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
        const double z = spt::normal_field(77, (i % 200) * 3.7, (i / 200) * 3.1, 20.0);
        sum += z, sum2 += z * z;
    }
    EXPECT_NEAR(sum / n, 0.0, 0.1);  // correlated samples: loose bounds
    EXPECT_NEAR(sum2 / n, 1.0, 0.15);
    EXPECT_NEAR(spt::normal_field(77, 100.0, 100.0, 20.0), spt::normal_field(77, 100.01, 100.0, 20.0), 0.01);
}

TEST(AugmentCoherent, SamePositionSameMotionInEveryNode) {
    // Node 1's cp 4 (30, 14) copied into node 2: with a shared centre and a field, both move alike.
    spt::Splines s = sample_splines();
    s.x[12] = 30;
    s.y[12] = 14;
    s.r[12] = 3;
    spt::PerturbParams p;
    p.sigma_factor = 1.0 / 6.0;
    p.coherence_px = 40;
    p.centre = spt::PerturbCentre::Selection;
    spt::perturb_splines(s, 3, {}, p, 8, 100, 100);
    EXPECT_EQ(s.x[4], s.x[12]);
    EXPECT_EQ(s.y[4], s.y[12]);
    EXPECT_EQ(s.r[4], s.r[12]);
    EXPECT_NE(s.x[4], 30.0f);
}

}  // namespace

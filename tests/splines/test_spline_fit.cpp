#include <spt/bspline.hpp>
#include <spt/spline_fit.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Samples {
    std::vector<float> x, y, r;
    std::size_t size() const { return x.size(); }
    void add(double px, double py, double pr) {
        x.push_back(static_cast<float>(px));
        y.push_back(static_cast<float>(py));
        r.push_back(static_cast<float>(pr));
    }
};

spt::SplineList fit(const Samples& s, const spt::FitParams& prm = {}) {
    spt::FitScratch scratch;
    spt::SplineList out;
    spt::fit_branch(s.x.data(), s.y.data(), s.r.data(), s.size(), prm, scratch, out);
    return out;
}

spt::SplinePoint eval(const spt::SplineList& l, std::size_t sp, double t) {
    const std::size_t o = l.spline_cp_offset[sp];
    return spt::evaluate_spline(l.degree[sp], l.x.data() + o, l.y.data() + o, l.r.data() + o,
                                l.control_points(sp), t);
}

// Structural invariants every fit must satisfy.
void check_well_formed(const spt::SplineList& l, const Samples& s) {
    ASSERT_EQ(l.spline_cp_offset.size(), l.size() + 1);
    ASSERT_EQ(l.spline_cp_offset.back(), l.x.size());
    ASSERT_EQ(l.x.size(), l.y.size());
    ASSERT_EQ(l.x.size(), l.r.size());
    EXPECT_LE(l.x.size(), s.size() + l.size());  // shared split samples are counted twice
    for (std::size_t i = 0; i < l.x.size(); ++i) {
        ASSERT_TRUE(std::isfinite(l.x[i]) && std::isfinite(l.y[i]) && std::isfinite(l.r[i]));
        EXPECT_GE(l.r[i], 0.0f);
    }
    for (std::size_t sp = 0; sp < l.size(); ++sp) {
        const int n = l.control_points(sp);
        EXPECT_GT(n, l.degree[sp]);
        EXPECT_LE(n, 12);
        EXPECT_LE(l.degree[sp], 3);
        if (sp + 1 < l.size()) {  // consecutive pieces share their end point exactly
            const std::size_t e = l.spline_cp_offset[sp + 1] - 1, b = l.spline_cp_offset[sp + 1];
            EXPECT_EQ(l.x[e], l.x[b]);
            EXPECT_EQ(l.y[e], l.y[b]);
            EXPECT_EQ(l.r[e], l.r[b]);
        }
    }
    if (l.size() > 0 && s.size() > 0) {  // branch end points are the first and last samples
        const auto p0 = eval(l, 0, 0.0), p1 = eval(l, l.size() - 1, 1.0);
        EXPECT_EQ(static_cast<float>(p0.x), s.x.front());
        EXPECT_EQ(static_cast<float>(p0.y), s.y.front());
        // Radii at the branch ends may be lowered a little by the conservative pass.
        EXPECT_LE(static_cast<float>(p0.r), s.r.front());
        EXPECT_GE(static_cast<float>(p0.r), 0.75f * s.r.front() - 1e-4f);
        EXPECT_EQ(static_cast<float>(p1.x), s.x.back());
        EXPECT_EQ(static_cast<float>(p1.y), s.y.back());
        EXPECT_LE(static_cast<float>(p1.r), s.r.back());
        EXPECT_GE(static_cast<float>(p1.r), 0.75f * s.r.back() - 1e-4f);
    }
}

void check_within_tolerance(const spt::SplineList& l, const Samples& s, const spt::FitParams& prm = {}) {
    const auto st = spt::max_fit_error(l, 0, l.size(), s.x.data(), s.y.data(), s.r.data(), s.size(), prm);
    EXPECT_LE(st.max_position_error, prm.tolerance_px + 1e-6) << "worst sample " << st.worst_sample;
    EXPECT_LE(st.max_combined_error, 1.0 + 1e-6);
}

TEST(SplineFit, StraightLineIsOneSegment) {
    Samples s;
    for (int i = 0; i <= 60; ++i) s.add(10 + i, 20 + 0.5 * i, 3.0);
    const auto l = fit(s);
    check_well_formed(l, s);
    ASSERT_EQ(l.size(), 1u);
    EXPECT_EQ(l.degree[0], 1);
    EXPECT_EQ(l.control_points(0), 2);
    const auto st = spt::max_fit_error(l, 0, 1, s.x.data(), s.y.data(), s.r.data(), s.size());
    EXPECT_LT(st.max_position_error, 1e-3);
    EXPECT_LT(st.max_radius_error, 1e-3);
}

TEST(SplineFit, StraightLineWithCurvedRadiusIsCubicWithFourPoints) {
    // The radius is a quadratic in the arc length: not a line, but exactly a cubic with 4 points.
    Samples s;
    for (int i = 0; i <= 80; ++i) {
        const double u = i / 80.0;
        s.add(5 + 0.6 * i, 7 + 0.8 * i, 2 + 12 * u * (1 - u));
    }
    const auto l = fit(s);
    check_well_formed(l, s);
    ASSERT_EQ(l.size(), 1u);
    EXPECT_EQ(l.degree[0], 3);
    EXPECT_EQ(l.control_points(0), 4);
    const auto st = spt::max_fit_error(l, 0, 1, s.x.data(), s.y.data(), s.r.data(), s.size());
    EXPECT_LT(st.max_position_error, 1e-3);
    EXPECT_LT(st.max_radius_error, 1e-3);
}

TEST(SplineFit, CircleArcWithinTolerance) {
    Samples s;
    const double R = 40;
    const int n = static_cast<int>(kPi * R);  // about 1 px apart
    for (int i = 0; i <= n; ++i) {
        const double a = kPi * i / n;
        s.add(100 + R * std::cos(a), 100 + R * std::sin(a), 4.0);
    }
    const auto l = fit(s);
    check_well_formed(l, s);
    EXPECT_EQ(l.size(), 1u);
    EXPECT_EQ(l.degree[0], 3);
    EXPECT_LE(l.control_points(0), 6);
    check_within_tolerance(l, s);
}

TEST(SplineFit, TighterToleranceNeedsMorePointsAndIsMet) {
    Samples s;
    for (int i = 0; i <= 200; ++i) s.add(i, 20 * std::sin(i / 15.0), 3 + 2 * std::sin(i / 40.0));
    spt::FitParams loose, tight;
    tight.tolerance_px = 0.2;
    tight.radius_tolerance_px = 0.1;
    const auto a = fit(s, loose), b = fit(s, tight);
    check_well_formed(a, s);
    check_well_formed(b, s);
    check_within_tolerance(a, s, loose);
    check_within_tolerance(b, s, tight);
    EXPECT_GT(b.x.size(), a.x.size());
}

TEST(SplineFit, SineWaveWithinTolerance) {
    Samples s;
    for (int i = 0; i <= 150; ++i) s.add(i, 50 + 20 * std::sin(i / 15.0), 5.0);
    const auto l = fit(s);
    check_well_formed(l, s);
    EXPECT_LE(l.size(), 2u);  // conservative radii need the curve within about half the tolerance
    check_within_tolerance(l, s);
}

TEST(SplineFit, RadiusRamps) {
    Samples lin, quad;
    for (int i = 0; i <= 100; ++i) lin.add(i, 10, 1 + 0.19 * i);
    for (int i = 0; i <= 100; ++i) quad.add(i, 10, 1 + 0.003 * i * i);  // r from 1 to 31
    const auto a = fit(lin), b = fit(quad);
    check_well_formed(a, lin);
    check_well_formed(b, quad);
    EXPECT_EQ(a.x.size(), 2u);  // linear radius along a line: a single segment
    check_within_tolerance(a, lin);
    check_within_tolerance(b, quad);
    // Radius steps need the separate radius tolerance to be honoured.
    Samples step;
    for (int i = 0; i <= 100; ++i) step.add(i, 10, i < 50 ? 2.0 : 9.0);
    const auto c = fit(step);
    check_well_formed(c, step);
    check_within_tolerance(c, step);
}

TEST(SplineFit, PixelStaircaseWithinTolerance) {
    // Integer skeleton pixels along a circle (8-connected staircase), radii rounded like an EDT.
    Samples s;
    const double R = 60;
    int px = -1, py = -1;
    for (int i = 0; i <= 2000; ++i) {
        const double a = 1.5 * kPi * i / 2000;
        const int qx = static_cast<int>(std::lround(200 + R * std::cos(a)));
        const int qy = static_cast<int>(std::lround(200 + R * std::sin(a)));
        if (qx == px && qy == py) continue;
        px = qx;
        py = qy;
        s.add(qx, qy, std::round(6 + 3 * std::sin(a)));
    }
    const auto l = fit(s);
    check_well_formed(l, s);
    check_within_tolerance(l, s);
}

// Index of the sample equal to the point (the wiggly samples are all distinct).
std::size_t find_sample(const Samples& s, float x, float y) {
    for (std::size_t i = 0; i < s.size(); ++i)
        if (s.x[i] == x && s.y[i] == y) return i;
    return std::numeric_limits<std::size_t>::max();
}

TEST(SplineFit, LongWigglyBranchIsSplitAndEveryPieceFits) {
    Samples s;
    double x = 0, y = 0;
    for (int i = 0; i < 2000; ++i) {
        const double heading = 2.5 * std::sin(i / 40.0) + 0.8 * std::sin(i / 9.0);
        x += std::cos(heading);
        y += std::sin(heading);
        s.add(x, y, 4 + 2 * std::sin(i / 25.0));
    }
    const auto l = fit(s);
    check_well_formed(l, s);
    ASSERT_GT(l.size(), 1u);
    std::size_t prev_end = 0;
    for (std::size_t sp = 0; sp < l.size(); ++sp) {
        const std::size_t o = l.spline_cp_offset[sp], e = l.spline_cp_offset[sp + 1] - 1;
        const std::size_t a = find_sample(s, l.x[o], l.y[o]), b = find_sample(s, l.x[e], l.y[e]);
        ASSERT_EQ(a, prev_end) << "piece " << sp << " does not start where the previous ended";
        ASSERT_LT(a, b);
        ASSERT_LT(b, s.size());
        prev_end = b;
        const auto st = spt::max_fit_error(l, sp, 1, s.x.data() + a, s.y.data() + a, s.r.data() + a,
                                           b - a + 1);
        EXPECT_LE(st.max_position_error, 1.45 + 1e-6) << "piece " << sp;
        EXPECT_LE(st.max_combined_error, 1.0 + 1e-6) << "piece " << sp;
    }
    EXPECT_EQ(prev_end, s.size() - 1);
    // Splitting should not be wasteful: far fewer control points than samples.
    EXPECT_LT(l.x.size(), s.size() / 8);
}

TEST(SplineFit, ClosedLoop) {
    Samples s;
    const int n = 200;
    for (int i = 0; i <= n; ++i) {
        const double a = 2 * kPi * (i % n) / n;
        s.add(100 + 30 * std::cos(a), 80 + 30 * std::sin(a), 5 + std::cos(a));
    }
    ASSERT_EQ(s.x.front(), s.x.back());
    const auto l = fit(s);
    check_well_formed(l, s);
    check_within_tolerance(l, s);
    const auto p0 = eval(l, 0, 0.0), p1 = eval(l, l.size() - 1, 1.0);
    EXPECT_EQ(p0.x, p1.x);
    EXPECT_EQ(p0.y, p1.y);
}

TEST(SplineFit, DegenerateInputs) {
    {
        Samples s;
        EXPECT_EQ(fit(s).size(), 0u);
    }
    {
        Samples s;
        s.add(3, 4, 2.5);
        const auto l = fit(s);
        check_well_formed(l, s);
        ASSERT_EQ(l.size(), 1u);
        EXPECT_EQ(l.degree[0], 0);
        EXPECT_EQ(l.control_points(0), 1);
        EXPECT_EQ(l.x[0], 3.0f);
        EXPECT_EQ(l.r[0], 2.5f);
    }
    {
        Samples s;
        s.add(3, 4, 2.5);
        s.add(9, 1, 4);
        const auto l = fit(s);
        check_well_formed(l, s);
        ASSERT_EQ(l.size(), 1u);
        EXPECT_EQ(l.degree[0], 1);
        EXPECT_EQ(l.control_points(0), 2);
    }
    {
        Samples s;
        for (int i = 0; i < 10; ++i) s.add(7, 7, 3);
        const auto l = fit(s);
        check_well_formed(l, s);
        ASSERT_EQ(l.size(), 1u);
        EXPECT_EQ(l.degree[0], 0);
    }
    {  // same position, varying radius: no chord length at all
        Samples s;
        for (int i = 0; i < 20; ++i) s.add(7, 7, 1 + (i % 5));
        const auto l = fit(s);
        check_well_formed(l, s);
    }
    {  // three samples, sharp corner
        Samples s;
        s.add(0, 0, 1);
        s.add(10, 10, 1);
        s.add(20, 0, 1);
        const auto l = fit(s);
        check_well_formed(l, s);
        check_within_tolerance(l, s);
    }
}

TEST(SplineFit, DuplicateSamplesGiveNoNaN) {
    Samples s;
    for (int i = 0; i <= 120; ++i)
        for (int k = 0; k < 3; ++k) s.add(i, 30 * std::sin(i / 20.0), 3);
    for (int k = 0; k < 40; ++k) s.add(120, 30 * std::sin(6.0), 3);  // long tail of one point
    const auto l = fit(s);
    check_well_formed(l, s);
    check_within_tolerance(l, s);
}

TEST(SplineFit, NonFiniteSamplesAreDropped) {
    Samples s;
    for (int i = 0; i <= 50; ++i) s.add(i, 0.02 * i * i, 2);
    s.x[10] = std::numeric_limits<float>::quiet_NaN();
    s.r[20] = std::numeric_limits<float>::infinity();
    const auto l = fit(s);
    ASSERT_GE(l.size(), 1u);
    for (float v : l.x) EXPECT_TRUE(std::isfinite(v));
    for (float v : l.r) EXPECT_TRUE(std::isfinite(v));
}

TEST(SplineFit, RandomBranchesRespectInvariants) {
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> turn(-0.6, 0.6), step(0.0, 1.5), rad(-0.4, 0.4);
    spt::FitScratch scratch;  // reused across branches, as a stage would
    for (int trial = 0; trial < 150; ++trial) {
        Samples s;
        const int n = 1 + static_cast<int>(rng() % 400);
        double x = 50, y = 50, h = 0, r = 5;
        for (int i = 0; i < n; ++i) {
            h += turn(rng);
            const double d = trial % 3 == 0 ? std::round(step(rng)) : step(rng);  // some duplicates
            x += d * std::cos(h);
            y += d * std::sin(h);
            r = std::max(0.0, r + rad(rng));
            if (trial % 5 == 0) s.add(std::round(x), std::round(y), std::round(r));
            else s.add(x, y, r);
        }
        spt::SplineList l;
        spt::fit_branch(s.x.data(), s.y.data(), s.r.data(), s.size(), {}, scratch, l);
        SCOPED_TRACE(trial);
        check_well_formed(l, s);
        check_within_tolerance(l, s);
    }
}

TEST(SplineFit, AppendsAndIsDeterministic) {
    Samples s;
    for (int i = 0; i <= 300; ++i) s.add(i, 40 * std::sin(i / 13.0), 3);
    spt::FitScratch scratch;
    spt::SplineList l;
    spt::fit_branch(s.x.data(), s.y.data(), s.r.data(), s.size(), {}, scratch, l);
    const std::size_t first = l.size();
    spt::fit_branch(s.x.data(), s.y.data(), s.r.data(), s.size(), {}, scratch, l);
    ASSERT_EQ(l.size(), 2 * first);
    for (std::size_t sp = 0; sp < first; ++sp) {
        EXPECT_EQ(l.degree[sp], l.degree[sp + first]);
        ASSERT_EQ(l.control_points(sp), l.control_points(sp + first));
        for (int k = 0; k < l.control_points(sp); ++k) {
            EXPECT_EQ(l.x[l.spline_cp_offset[sp] + k], l.x[l.spline_cp_offset[sp + first] + k]);
            EXPECT_EQ(l.y[l.spline_cp_offset[sp] + k], l.y[l.spline_cp_offset[sp + first] + k]);
        }
    }
}

TEST(SplineFit, MaxFitErrorSeesBadFits) {
    // The oracle itself must report real deviations: a line against an arc.
    Samples s;
    for (int i = 0; i <= 100; ++i) s.add(i, 0.004 * i * (100 - i), 2);  // bulge of 10 px
    spt::SplineList l;
    l.degree.push_back(1);
    l.x = {0, 100};
    l.y = {0, 0};
    l.r = {2, 2};
    l.spline_cp_offset = {0, 2};
    const auto st = spt::max_fit_error(l, 0, 1, s.x.data(), s.y.data(), s.r.data(), s.size());
    EXPECT_NEAR(st.max_position_error, 10.0, 1e-3);
    EXPECT_EQ(st.worst_sample, 50u);
    EXPECT_NEAR(st.max_radius_error, 0.0, 1e-6);
}

}  // namespace

namespace {

Samples wiggle(int n) {
    Samples s;
    for (int i = 0; i < n; ++i) s.add(i * 0.9, 25 * std::sin(i / 17.0) + 5 * std::sin(i / 5.0), 4 + std::sin(i / 30.0));
    return s;
}

TEST(SplineFit, LowerMaxDegreeIsHonoured) {
    const Samples s = wiggle(300);
    for (int deg : {1, 2}) {
        spt::FitParams prm;
        prm.max_degree = deg;
        const auto l = fit(s, prm);
        SCOPED_TRACE(deg);
        check_well_formed(l, s);
        check_within_tolerance(l, s, prm);
        for (auto d : l.degree) EXPECT_LE(d, deg);
    }
}

TEST(SplineFit, ZeroToleranceTerminatesWithExactPieces) {
    const Samples s = wiggle(200);
    spt::FitParams prm;
    prm.tolerance_px = 0.0;
    prm.radius_tolerance_px = 0.0;
    const auto l = fit(s, prm);
    check_well_formed(l, s);
    const auto st = spt::max_fit_error(l, 0, l.size(), s.x.data(), s.y.data(), s.r.data(), s.size());
    EXPECT_LT(st.max_position_error, 1e-3);
    EXPECT_LT(st.max_radius_error, 1e-3);
}

TEST(SplineFit, FewerPointsThanSamplesAlways) {
    // Short branches: the count of control points never exceeds the count of samples.
    for (int n = 3; n <= 16; ++n) {
        Samples s;
        for (int i = 0; i < n; ++i) s.add(i, (i % 2) * 3.0, 1 + (i % 3));  // zig-zag, hard to fit
        const auto l = fit(s);
        SCOPED_TRACE(n);
        check_well_formed(l, s);
        check_within_tolerance(l, s);
        for (std::size_t sp = 0; sp < l.size(); ++sp) EXPECT_LE(l.control_points(sp), n);
    }
}

}  // namespace

namespace {

TEST(SplineFit, ExtremeParametersAndValuesStayFinite) {
    const Samples w = wiggle(150);
    for (int cap : {0, 1, 2, 3, 40}) {
        spt::FitParams prm;
        prm.max_control_points = cap;
        const auto l = fit(w, prm);
        SCOPED_TRACE(cap);
        ASSERT_GE(l.size(), 1u);
        for (std::size_t sp = 0; sp < l.size(); ++sp) {
            EXPECT_GT(l.control_points(sp), l.degree[sp]);
            EXPECT_LE(l.control_points(sp), std::max(cap, 2));
        }
        check_within_tolerance(l, w, prm);
    }
    Samples huge;
    for (int i = 0; i < 50; ++i) huge.add(1e20 * std::sin(i * 0.3), 1e20 * i, 1e19);
    const auto l = fit(huge);
    ASSERT_GE(l.size(), 1u);
    for (std::size_t i = 0; i < l.x.size(); ++i)
        EXPECT_TRUE(std::isfinite(l.x[i]) && std::isfinite(l.y[i]) && std::isfinite(l.r[i]));
    Samples neg;  // negative radii are clamped to zero
    for (int i = 0; i < 30; ++i) neg.add(i, 0, -1);
    const auto n = fit(neg);
    for (float r : n.r) EXPECT_EQ(r, 0.0f);
}

}  // namespace

namespace {

// Largest excess of the rebuilt discs over the samples' union of discs along their polyline: for
// curve points every 1/64 knot span, r(t) + min over all sample segments of min_u |C(t) - P(u)| -
// rho(u) (rho linear between the samples' radii). <= e means every rebuilt disc lies within e of
// the samples' union. Brute force over all segments (independent of the fitter's windowed search).
double max_excess_over_tube(const spt::SplineList& l, const Samples& s) {
    double worst = -std::numeric_limits<double>::infinity();
    for (std::size_t sp = 0; sp < l.size(); ++sp) {
        const int spans = std::max(1, l.control_points(sp) - l.degree[sp]);
        for (int k = 0; k <= 64 * spans; ++k) {
            const auto q = eval(l, sp, static_cast<double>(k) / (64 * spans));
            double gap = std::numeric_limits<double>::infinity();
            for (std::size_t i = 0; i + 1 < s.size(); ++i) {
                // Fine sampling of the segment (the test does not share the fitter's closed form).
                for (int j = 0; j <= 32; ++j) {
                    const double u = j / 32.0;
                    const double px = s.x[i] + u * (s.x[i + 1] - s.x[i]), py = s.y[i] + u * (s.y[i + 1] - s.y[i]);
                    const double pr = s.r[i] + u * (s.r[i + 1] - s.r[i]);
                    gap = std::min(gap, std::hypot(q.x - px, q.y - py) - pr);
                }
            }
            worst = std::max(worst, q.r + gap);
        }
    }
    return worst;
}

Samples noisy_circle(double radius, double noise, double rnoise, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> d(-1.0, 1.0);
    Samples s;
    const int n = static_cast<int>(1.8 * kPi * radius);  // about 1 px apart, 0.9 of a turn
    for (int i = 0; i <= n; ++i) {
        const double a = 1.8 * kPi * i / n;
        const double rr = radius + noise * d(rng);
        s.add(50 + rr * std::cos(a), 50 + rr * std::sin(a), std::max(0.0, 4 + 0.5 * std::sin(3 * a) + rnoise * d(rng)));
    }
    return s;
}

TEST(SplineFit, RebuiltUnionOfNoisyCircleStaysWithinSamplesUnion) {
    for (unsigned seed = 1; seed <= 4; ++seed) {
        const Samples s = noisy_circle(30, 0.3, 0.3, seed);  // about a skeleton's pixel jitter
        SCOPED_TRACE(seed);
        for (double tol : {1.45, 0.3}) {
            spt::FitParams prm;
            prm.tolerance_px = prm.radius_tolerance_px = tol;
            const auto l = fit(s, prm);
            check_well_formed(l, s);
            EXPECT_LE(max_excess_over_tube(l, s), 0.2 + 0.02) << "tolerance " << tol;
            // Coverage: every sample's disc is within the tolerance of a rebuilt disc.
            const auto st = spt::max_fit_error(l, 0, l.size(), s.x.data(), s.y.data(), s.r.data(), s.size(), prm);
            EXPECT_LE(st.max_position_error, tol + 1e-6);
            EXPECT_LE(st.max_coverage_deficit, tol + 0.02) << "tolerance " << tol;
            // Conservative radii cost control points (the curve must follow the jitter more
            // closely to keep covering the samples), but within bounds.
            EXPECT_LE(l.x.size(), tol > 1 ? s.size() / 5 : s.size()) << "tolerance " << tol;
        }
        // Without the conservative pass the same fit spills well beyond the allowance.
        spt::FitParams loose;
        loose.spill_allowance_px = -1;
        EXPECT_GT(max_excess_over_tube(fit(s, loose), s), 0.4);
    }
}

TEST(SplineFit, ConservativeRadiiKeepCleanShapesExact) {
    // Samples that a spline represents exactly need no lowering: the radii stay those of the samples.
    Samples s;
    for (int i = 0; i <= 80; ++i) {
        const double u = i / 80.0;
        s.add(5 + 0.6 * i, 7 + 0.8 * i, 2 + 12 * u * (1 - u));
    }
    const auto l = fit(s);
    ASSERT_EQ(l.size(), 1u);
    const auto st = spt::max_fit_error(l, 0, 1, s.x.data(), s.y.data(), s.r.data(), s.size());
    EXPECT_LT(st.max_radius_error, 0.05);
    EXPECT_LE(max_excess_over_tube(l, s), 0.2 + 1e-3);
}

TEST(SplineFit, ThinStaircaseStaysInsideItsTube) {
    // 1-px lines (radius 0) cannot be made conservative by radii: the curve must stay near them.
    Samples s;
    int px = -1, py = -1;
    for (int i = 0; i <= 600; ++i) {
        const double a = kPi * i / 600;
        const int qx = static_cast<int>(std::lround(100 + 40 * std::cos(a)));
        const int qy = static_cast<int>(std::lround(100 + 25 * std::sin(a)));
        if (qx == px && qy == py) continue;
        px = qx;
        py = qy;
        s.add(qx, qy, 0.0);
    }
    const auto l = fit(s);
    check_well_formed(l, s);
    check_within_tolerance(l, s);
    for (float r : l.r) EXPECT_EQ(r, 0.0f);
    EXPECT_LT(l.x.size(), s.size() / 3);
}

}  // namespace

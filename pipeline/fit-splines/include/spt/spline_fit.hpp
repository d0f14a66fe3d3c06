// Per-branch B-spline fitting of medial-axis samples (x, y, r) (DESIGN.md 4.3).
//
// Every spline is clamped with uniform knots, exactly as evaluated by spt/bspline.hpp, so only the
// degree and the control points need to be stored. Samples get chord-length parameters; the first
// and last control points are the first and last samples (end points interpolated exactly, so
// branches meeting at a junction keep identical end points); the interior control points are the
// least-squares solution of one banded normal-equations system shared by x, y and r. The number of
// control points grows until both the largest sample-to-curve distance (Newton projection) and the
// largest radius deviation are within tolerance; a branch that still fails at the control-point cap
// is split at a sample (both pieces contain it, so the rebuilt shape has no gap) and each piece is
// fitted on its own.
//
// Conservative radii: the samples' radii are inscribed, so the shape they describe is the union of
// their discs along the sample polyline (the "tube": discs with radius interpolated linearly between
// consecutive samples). A curve that deviates from the samples by up to the tolerances would let
// its discs poke out of that tube by up to the sum of both tolerances. So every accepted trial is
// checked at dense curve points t for the excess e(t) = r(t) + min over nearby polyline segments of
// min_u (|C(t) - P(u)| - rho(u)) (the disc at t lies inside the tube up to e(t)); the interior
// radius control points whose support holds e > spill_allowance_px are lowered by that amount
// (clamped at r >= 0); where the end control points carry most of the weight, the radius of a branch
// end (never its position, nor a split point shared with the next piece) is lowered too, by at most
// a quarter of the sample's radius. The trial is accepted only if afterwards every sample is still within
// the tolerances and covered (its disc reaches at most coverage_tolerance_px beyond the curve's
// disc at its nearest point) and no disc of positive radius sticks out by more than the allowance.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace spt {

struct FitParams {
    double tolerance_px = 1.45;         // max distance of a sample (x, y) to the curve
    double radius_tolerance_px = 1.0;   // max |r_sample - r(t*)| at the projection t*
    int max_degree = 3;                 // clamped to [1, 3]
    int max_control_points = 12;        // per spline (at least 2; the degree stays below it);
                                        // longer branches are split
    double spill_allowance_px = 0.2;    // max excess of a curve disc over the samples' tube;
                                        // negative = no conservative radius pass
    double coverage_tolerance_px = 0.0; // with the conservative pass: max coverage deficit of a
                                        // sample (see FitStats); <= 0 means tolerance_px
};

// Splines in structure-of-arrays form: spline s has degree[s] and control points
// [spline_cp_offset[s], spline_cp_offset[s + 1]) of x, y, r.
struct SplineList {
    std::vector<std::uint8_t> degree;
    std::vector<std::uint32_t> spline_cp_offset{0};
    std::vector<float> x, y, r;

    std::size_t size() const { return degree.size(); }
    int control_points(std::size_t s) const {
        return static_cast<int>(spline_cp_offset[s + 1] - spline_cp_offset[s]);
    }
    void clear() {
        degree.clear();
        spline_cp_offset.assign(1, 0);
        x.clear();
        y.clear();
        r.clear();
    }
};

// Reusable buffers; one per thread. Contents are meaningless between calls.
// One segment between consecutive samples, prepared for the tube-gap test of the conservative radii.
struct TubeSegment {
    double ux, uy, u_min, u_max, slope, shift;
    double point_r;  // a segment of no length: the larger radius of its two samples
    bool point;
};

struct FitScratch {
    std::vector<double> px, py, pr;     // cleaned samples of the branch
    std::vector<double> t;              // chord-length sample parameters of the current piece
    std::vector<double> tc, tp;         // corrected parameters, projections of the samples
    std::vector<double> band;           // banded normal matrix / its Cholesky factor
    std::vector<double> bx, by, br;     // right-hand sides / solutions
    std::vector<float> cx, cy, cr;      // control points of the current trial
    std::vector<float> kx, ky, kr;      // control points of the best accepted trial
    std::vector<std::array<double, 12>> curve_polys;  // the trial as span polynomials (x, y, r)
    std::vector<double> gap;            // dense curve points: tube gap min(|C - P| - rho) ...
    std::vector<double> dense_basis;    // ... their basis functions (degree + 1 each) ...
    std::vector<int> dense_first;       // ... and the index of the first control point they weight
    std::vector<double> target;         // ... and the radius fitted there
    std::vector<double> lower;          // per control point: how much its radius must drop
    std::vector<TubeSegment> segments;  // sample segments of the branch (prepare_segments)
    std::size_t work = 0;               // samples visited by solves and error scans (accumulates)
    // Per control-point count, the trial solved with the current piece's chord parameters and,
    // once an error scan has run over all its samples, their projections on it: the searches
    // come back to the same counts (the conservative one starts where the plain one ended), and
    // lowering radii moves no curve point, so a later scan only re-reads the radius there.
    struct SolvedTrial {
        std::uint64_t piece = 0, projected = 0;  // `piece` of the solve / of the recorded scan
        int degree = 0;
        std::vector<float> x, y, r;
        std::vector<double> t, d2;  // per sample: parameter and squared distance of its projection
    };
    std::vector<SolvedTrial> solved;    // indexed by control-point count
    std::uint64_t piece = 0;            // pieces started so far (0: none)
    int current = -1;                   // count whose solve s.cx, s.cy hold (-1: none kept)
};

struct FitStats {
    double max_position_error = 0.0;  // px, sample to the nearest curve point
    double max_radius_error = 0.0;    // px, at that nearest point (max_fit_error) or at t* (fitter)
    // max_fit_error only: max over samples of min over curve points of
    // max(|C_xy - s_xy| / tolerance_px, |C_r - s_r| / radius_tolerance_px); <= 1 means some curve
    // point is within both tolerances of every sample (robust where the curve nearly touches itself,
    // so that the nearest point in (x, y) is on another stretch of the curve).
    double max_combined_error = 0.0;
    // Max over samples of |C_xy - s_xy| + s_r - C_r at the sample's (approximate) nearest curve
    // point: how far the sample's disc reaches beyond the rebuilt disc there (<= 0: covered).
    double max_coverage_deficit = 0.0;
    std::size_t worst_sample = 0;     // index of the sample with the largest position error
};

// Fits the n samples of one branch and appends one or more splines to `out` (several when the
// branch had to be split; consecutive pieces share their end points). Non-finite samples are
// dropped. n == 0 appends nothing; a single (or n identical) sample(s) give a degree-0 spline with
// one control point (a disc). Never produces more control points than samples, never NaN/inf.
void fit_branch(const float* x, const float* y, const float* r, std::size_t n, const FitParams& params,
                FitScratch& scratch, SplineList& out);

// Error of the splines [first, first + count) of `list` against n samples, independent of the
// fitter: every sample is matched to the nearest point of the curves found by dense sampling
// (`samples_per_span` per knot span) refined by Newton steps; the radius error is taken at that
// point; the combined error (see FitStats) uses the tolerances of `params`. Meant for tests and
// diagnostics (cost O(n * total curve samples)). The coverage deficit is the minimum over the
// dense curve points and the refined nearest point.
FitStats max_fit_error(const SplineList& list, std::size_t first, std::size_t count, const float* x,
                       const float* y, const float* r, std::size_t n, const FitParams& params = {},
                       int samples_per_span = 32);

}  // namespace spt

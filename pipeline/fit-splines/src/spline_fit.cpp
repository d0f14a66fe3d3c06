#include "spt/spline_fit.hpp"

#include <spt/bspline.hpp>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>

namespace spt {
namespace {

constexpr int kBand = kMaxSplineDegree + 1;

// Non-zero basis functions at t of the uniform clamped spline (n control points, degree p);
// returns the index of the first control point they multiply.
inline int basis_at(double t, int n, int p, double* b) {
    return basis_from_polys(uniform_span_basis(p, n), t, n, p, b);
}

// Control points (x, y interleaved) of the derivative of a uniform clamped spline. The derivative
// of the (n, p) spline is the uniform clamped (n - 1, p - 1) spline with these points (its knot
// vector is the original one without the first and last knot, which is again uniform clamped).
template <class T>
void derivative_points(const T* px, const T* py, std::ptrdiff_t stride, int n, int p, double* out) {
    for (int i = 0; i + 1 < n; ++i) {
        const double du = clamped_knot(i + p + 1, n, p) - clamped_knot(i + 1, n, p);
        const double f = du > 0.0 ? static_cast<double>(p) / du : 0.0;
        out[2 * i] = f * (static_cast<double>(px[(i + 1) * stride]) - static_cast<double>(px[i * stride]));
        out[2 * i + 1] = f * (static_cast<double>(py[(i + 1) * stride]) - static_cast<double>(py[i * stride]));
    }
}

// A trial spline plus its first and second derivative control points, ready for projection.
struct CurveView {
    int p = 0, n = 0;
    const float* cx = nullptr;
    const float* cy = nullptr;
    const float* cr = nullptr;
    const double* d1 = nullptr;  // n - 1 points, degree p - 1 (valid when p >= 1)
    const double* d2 = nullptr;  // n - 2 points, degree p - 2 (valid when p >= 2)
};

struct CurvePoint {
    double x, y, r, dx, dy, ddx, ddy;
};

// Point, radius and first two (x, y) derivatives at t in one Cox-de Boor pass: the triangle's
// rows for degrees p - 1 and p - 2 on the same span are the bases of the derivative splines.
// The degree is a template parameter so that the triangle unrolls (this is the fitter's hot loop).
template <int P>
CurvePoint eval_xy(const CurveView& c, double t) {
    constexpr int p = P;
    const int n = c.n;
    const int span = clamped_span(t, n, p);
    const double inv = 1.0 / static_cast<double>(n - p);
    const auto knot = [&](int i) { return i <= p ? 0.0 : (i >= n ? 1.0 : (i - p) * inv); };
    std::array<double, kBand> left{}, right{}, N{}, N1{}, N2{};
    N[0] = 1.0;
    for (int j = 1; j <= p; ++j) {
        if (j == p - 1) N2 = N;
        if (j == p) N1 = N;
        left[j] = t - knot(span + 1 - j);
        right[j] = knot(span + j) - t;
        double saved = 0.0;
        for (int k = 0; k < j; ++k) {
            const double denom = right[k + 1] + left[j - k];
            const double temp = denom != 0.0 ? N[k] / denom : 0.0;
            N[k] = saved + right[k + 1] * temp;
            saved = left[j - k] * temp;
        }
        N[j] = saved;
    }
    const int f = span - p;
    CurvePoint q{0, 0, 0, 0, 0, 0, 0};
    for (int k = 0; k <= p; ++k) {
        q.x += N[k] * c.cx[f + k];
        q.y += N[k] * c.cy[f + k];
        q.r += N[k] * c.cr[f + k];
    }
    for (int k = 0; k < p; ++k) {
        q.dx += N1[k] * c.d1[2 * (f + k)];
        q.dy += N1[k] * c.d1[2 * (f + k) + 1];
    }
    for (int k = 0; k + 1 < p; ++k) {
        q.ddx += N2[k] * c.d2[2 * (f + k)];
        q.ddy += N2[k] * c.d2[2 * (f + k) + 1];
    }
    return q;
}

struct Projection {
    double t, d2, r;  // parameter, squared (x, y) distance, curve radius there
};

// Local projection of (sx, sy) onto the curve by Newton steps on |C(t) - s|^2 from t0; returns
// the best point seen (so the distance is always that of a real curve point: an upper bound).
template <int P, class Eval>
Projection project_with(const Eval& eval, double sx, double sy, double t0, int steps) {
    double t = t0;
    Projection best{t0, std::numeric_limits<double>::infinity(), 0.0};
    for (int it = 0;; ++it) {
        const CurvePoint q = eval(t);
        const double ex = q.x - sx, ey = q.y - sy;
        const double d2 = ex * ex + ey * ey;
        if (d2 < best.d2) best = {t, d2, q.r};
        if (it == steps || P == 0) break;
        const double g = q.dx * ex + q.dy * ey;
        const double speed2 = q.dx * q.dx + q.dy * q.dy;
        double h = speed2 + q.ddx * ex + q.ddy * ey;
        if (!(h > 0.25 * speed2)) h = speed2;  // keep the step a descent step (Gauss-Newton)
        if (!(h > 1e-300)) break;
        const double tn = std::clamp(t - g / h, 0.0, 1.0);
        if (!std::isfinite(tn) || tn == t) break;
        // A step moving the point by under 1e-4 px changes the distance by far less than that.
        if (std::abs(tn - t) * std::sqrt(speed2) < 1e-4 && it > 0) break;
        t = tn;
    }
    return best;
}

// Projection by Cox-de Boor evaluation (the independent oracle of max_fit_error).
Projection project(const CurveView& c, double sx, double sy, double t0, int steps) {
    static_assert(kMaxSplineDegree == 3);
    switch (c.p) {
        case 0: return project_with<0>([&](double t) { return eval_xy<0>(c, t); }, sx, sy, t0, steps);
        case 1: return project_with<1>([&](double t) { return eval_xy<1>(c, t); }, sx, sy, t0, steps);
        case 2: return project_with<2>([&](double t) { return eval_xy<2>(c, t); }, sx, sy, t0, steps);
        default: return project_with<3>([&](double t) { return eval_xy<3>(c, t); }, sx, sy, t0, steps);
    }
}

// A trial curve as one polynomial per knot span (x, y, r; 4 coefficients each, power basis in
// the span's local parameter), for the fitter's many projections: value and derivatives by
// Horner steps instead of a Cox-de Boor pass each.
struct CurvePolys {
    int p = 0, n = 0;
    const std::array<double, 12>* coef = nullptr;

    template <int P>
    CurvePoint eval(double t) const {
        const int k = clamped_span(t, n, P) - P;
        const double spans = static_cast<double>(n - P);
        const double tau = t * spans - k;
        const double* c = coef[k].data();
        CurvePoint q{c[P], c[4 + P], c[8 + P], 0, 0, 0, 0};
        for (int e = P - 1; e >= 0; --e) {
            q.x = q.x * tau + c[e];
            q.y = q.y * tau + c[4 + e];
            q.r = q.r * tau + c[8 + e];
        }
        if constexpr (P >= 1) {
            double dx = P * c[P], dy = P * c[4 + P];
            for (int e = P - 1; e >= 1; --e) {
                dx = dx * tau + e * c[e];
                dy = dy * tau + e * c[4 + e];
            }
            q.dx = dx * spans;
            q.dy = dy * spans;
        }
        if constexpr (P >= 2) {
            double ddx = P * (P - 1) * c[P], ddy = P * (P - 1) * c[4 + P];
            for (int e = P - 1; e >= 2; --e) {
                ddx = ddx * tau + e * (e - 1) * c[e];
                ddy = ddy * tau + e * (e - 1) * c[4 + e];
            }
            q.ddx = ddx * spans * spans;
            q.ddy = ddy * spans * spans;
        }
        return q;
    }
};

Projection project(const CurvePolys& c, double sx, double sy, double t0, int steps) {
    switch (c.p) {
        case 0: return project_with<0>([&](double t) { return c.eval<0>(t); }, sx, sy, t0, steps);
        case 1: return project_with<1>([&](double t) { return c.eval<1>(t); }, sx, sy, t0, steps);
        case 2: return project_with<2>([&](double t) { return c.eval<2>(t); }, sx, sy, t0, steps);
        default: return project_with<3>([&](double t) { return c.eval<3>(t); }, sx, sy, t0, steps);
    }
}

// The curve's radius at t, exactly as project() reports it for a projection at t.
double radius_at(const CurvePolys& c, double t) {
    switch (c.p) {
        case 0: return c.eval<0>(t).r;
        case 1: return c.eval<1>(t).r;
        case 2: return c.eval<2>(t).r;
        default: return c.eval<3>(t).r;
    }
}

// Per sample segment, the constants of Fitter::segment_gap, computed once per branch (every trial
// of every piece measures against the same segments). Along the unit direction (ux, uy),
// rho(u) = r_i + slope * u; the stationary point of |Q - P(u)| - rho(u) lies shift * h beyond the
// foot of the perpendicular (h: distance to the line), clamped to [u_min, u_max]: the segment, or
// its end of larger radius when |slope| >= 1 (that end's disc then holds the whole tube).
void prepare_segments(FitScratch& s) {
    const std::size_t m = s.px.size();
    s.segments.resize(m > 0 ? m - 1 : 0);
    for (std::size_t i = 0; i + 1 < m; ++i) {
        const double dx = s.px[i + 1] - s.px[i], dy = s.py[i + 1] - s.py[i], dr = s.pr[i + 1] - s.pr[i];
        const double len2 = dx * dx + dy * dy;
        TubeSegment& g = s.segments[i];
        if (!(len2 > 1e-18)) {  // a point: the larger of the two discs
            g = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, std::max(s.pr[i], s.pr[i + 1]), true};
            continue;
        }
        const double len = std::sqrt(len2);
        const double k = dr / len;
        if (k >= 1.0)
            g = {dx / len, dy / len, len, len, k, 0.0, 0.0, false};
        else if (k <= -1.0)
            g = {dx / len, dy / len, 0.0, 0.0, k, 0.0, 0.0, false};
        else
            g = {dx / len, dy / len, 0.0, len, k, k / std::sqrt(1.0 - k * k), 0.0, false};
    }
}

struct Fitter {
    const FitParams& prm;
    FitScratch& s;
    SplineList& out;
    int max_degree;
    std::size_t accepted_samples = 0, accepted_pieces = 0;  // pieces emitted so far in this branch
    const double* tparam = nullptr;  // sample parameters in use: s.t (chord length) or s.tc

    // Chord-length parameters of samples [a, b] into s.t (uniform when the piece has no length).
    void parametrize(std::size_t a, std::size_t b) {
        const std::size_t m = b - a + 1;
        s.t.resize(m);
        s.t[0] = 0.0;
        double len = 0.0;
        for (std::size_t i = 1; i < m; ++i) {
            len += std::hypot(s.px[a + i] - s.px[a + i - 1], s.py[a + i] - s.py[a + i - 1]);
            s.t[i] = len;
        }
        if (len > 0.0 && std::isfinite(len)) {
            for (std::size_t i = 1; i < m; ++i) s.t[i] /= len;
        } else {
            for (std::size_t i = 1; i < m; ++i) s.t[i] = static_cast<double>(i) / static_cast<double>(m - 1);
        }
        s.t[m - 1] = 1.0;
        tparam = s.t.data();
    }

    // Fit with `ncp` points, then `rounds` times replace each sample's parameter by its projection
    // on the curve (kept non-decreasing, ends pinned) and refit: the chord-length parameters are
    // only a first guess of where each sample belongs. Leaves tparam at the chord parameters.
    bool corrected_fit(std::size_t a, std::size_t b, int p, int ncp, int rounds) {
        const std::size_t m = b - a + 1;
        tparam = s.t.data();
        solve(a, b, p, ncp);
        measure(a, b, p, ncp, false, true);
        bool good = false;
        for (int round = 0; round < rounds && !good; ++round) {
            s.tc.resize(m);
            double run = 0.0;
            for (std::size_t i = 0; i < m; ++i) s.tc[i] = run = std::max(run, s.tp[i]);
            s.tc[0] = 0.0;
            s.tc[m - 1] = 1.0;
            tparam = s.tc.data();
            solve(a, b, p, ncp);
            good = ok(measure(a, b, p, ncp, false, round + 1 < rounds)) && conservative(a, b, p, ncp);
        }
        tparam = s.t.data();
        return good;
    }

    // Banded Cholesky A = L L^T in place of s.band (u unknowns, half bandwidth p, row j holds
    // columns j - d at j * (p + 1) + d).
    void factor_band(int u, int p) {
        const int w = p + 1;
        double* L = s.band.data();
        for (int j = 0; j < u; ++j) {
            const int k0 = std::max(0, j - p);
            for (int k = k0; k <= j; ++k) {
                double v = L[static_cast<std::size_t>(j) * w + (j - k)];
                for (int l = std::max(k0, k - p); l < k; ++l)
                    v -= L[static_cast<std::size_t>(j) * w + (j - l)] * L[static_cast<std::size_t>(k) * w + (k - l)];
                if (k == j) {
                    L[static_cast<std::size_t>(j) * w] = std::sqrt(std::max(v, 1e-300));
                } else {
                    L[static_cast<std::size_t>(j) * w + (j - k)] = v / L[static_cast<std::size_t>(k) * w];
                }
            }
        }
    }

    // Solves L L^T q = rhs in place with the factor of factor_band.
    void solve_band(double* rhs, int u, int p) const {
        const int w = p + 1;
        const double* L = s.band.data();
        for (int j = 0; j < u; ++j) {  // L z = rhs
            double v = rhs[j];
            for (int k = std::max(0, j - p); k < j; ++k) v -= L[static_cast<std::size_t>(j) * w + (j - k)] * rhs[k];
            rhs[j] = v / L[static_cast<std::size_t>(j) * w];
        }
        for (int j = u - 1; j >= 0; --j) {  // L^T q = z
            double v = rhs[j];
            for (int k = j + 1; k <= std::min(u - 1, j + p); ++k)
                v -= L[static_cast<std::size_t>(k) * w + (k - j)] * rhs[k];
            rhs[j] = v / L[static_cast<std::size_t>(j) * w];
        }
    }

    // Least-squares control points for samples [a, b] with parameters tparam, end points fixed.
    void solve(std::size_t a, std::size_t b, int p, int ncp) {
        assert(ncp > p && p >= 1 && static_cast<std::size_t>(ncp) <= b - a + 1);
        const bool chord = tparam == s.t.data();
        const std::size_t slot = static_cast<std::size_t>(ncp);
        if (chord && slot < s.solved.size() && s.solved[slot].piece == s.piece && s.solved[slot].degree == p) {
            const FitScratch::SolvedTrial& known = s.solved[slot];
            s.cx = known.x;
            s.cy = known.y;
            s.cr = known.r;
            s.current = ncp;
            return;
        }
        s.current = -1;
        s.cx.resize(ncp);
        s.cy.resize(ncp);
        s.cr.resize(ncp);
        const int last = ncp - 1;
        s.cx[0] = static_cast<float>(s.px[a]);
        s.cy[0] = static_cast<float>(s.py[a]);
        s.cr[0] = static_cast<float>(s.pr[a]);
        s.cx[last] = static_cast<float>(s.px[b]);
        s.cy[last] = static_cast<float>(s.py[b]);
        s.cr[last] = static_cast<float>(s.pr[b]);
        const int u = ncp - 2;  // unknowns: control points 1 .. ncp - 2
        if (u <= 0) {
            keep_solution(chord, p, ncp);
            return;
        }
        const int w = p + 1;
        s.band.assign(static_cast<std::size_t>(u) * w, 0.0);  // (row j, col j - d) at j * w + d
        s.bx.assign(u, 0.0);
        s.by.assign(u, 0.0);
        s.br.assign(u, 0.0);
        const double fx[2] = {s.px[a], s.px[b]}, fy[2] = {s.py[a], s.py[b]}, fr[2] = {s.pr[a], s.pr[b]};
        const std::size_t m = b - a + 1;
        s.work += m;
        std::array<double, kBand> bs{};
        for (std::size_t i = 0; i < m; ++i) {
            const int f = basis_at(tparam[i], ncp, p, bs.data());
            const double sx = s.px[a + i], sy = s.py[a + i], sr = s.pr[a + i];
            for (int k = 0; k <= p; ++k) {
                const int ck = f + k;
                if (ck == 0 || ck == last) continue;
                const int row = ck - 1;
                const double bk = bs[k];
                double rx = bk * sx, ry = bk * sy, rr = bk * sr;
                for (int l = 0; l <= p; ++l) {
                    const int cl = f + l;
                    const double v = bk * bs[l];
                    if (cl == 0 || cl == last) {
                        const int e = cl == 0 ? 0 : 1;
                        rx -= v * fx[e];
                        ry -= v * fy[e];
                        rr -= v * fr[e];
                    } else if (l <= k) {
                        s.band[static_cast<std::size_t>(row) * w + (k - l)] += v;
                    }
                }
                s.bx[row] += rx;
                s.by[row] += ry;
                s.br[row] += rr;
            }
        }
        // Tiny first-difference penalty lambda * sum |Q_{i+1} - Q_i|^2: makes the system positive
        // definite even when a knot span holds no sample (duplicates, clustered parameters).
        const double lambda = 1e-9 * std::max(1.0, static_cast<double>(m) / ncp);
        for (int j = 0; j < u; ++j) {
            s.band[static_cast<std::size_t>(j) * w] += 2.0 * lambda;
            if (j > 0) s.band[static_cast<std::size_t>(j) * w + 1] -= lambda;
        }
        s.bx[0] += lambda * fx[0];
        s.by[0] += lambda * fy[0];
        s.br[0] += lambda * fr[0];
        s.bx[u - 1] += lambda * fx[1];
        s.by[u - 1] += lambda * fy[1];
        s.br[u - 1] += lambda * fr[1];
        factor_band(u, p);
        for (double* rhs : {s.bx.data(), s.by.data(), s.br.data()}) solve_band(rhs, u, p);
        for (int j = 0; j < u; ++j) {
            const double tj = static_cast<double>(j + 1) / last;
            const auto lerp = [tj](double e0, double e1) { return e0 + (e1 - e0) * tj; };
            const double qx = std::isfinite(s.bx[j]) ? s.bx[j] : lerp(fx[0], fx[1]);
            const double qy = std::isfinite(s.by[j]) ? s.by[j] : lerp(fy[0], fy[1]);
            const double qr = std::isfinite(s.br[j]) ? s.br[j] : lerp(fr[0], fr[1]);
            constexpr double big = 1e30;
            s.cx[j + 1] = static_cast<float>(std::clamp(qx, -big, big));
            s.cy[j + 1] = static_cast<float>(std::clamp(qy, -big, big));
            s.cr[j + 1] = static_cast<float>(std::clamp(qr, 0.0, big));
        }
        keep_solution(chord, p, ncp);
    }

    void keep_solution(bool chord, int p, int ncp) {
        if (!chord) return;
        const std::size_t slot = static_cast<std::size_t>(ncp);
        if (s.solved.size() <= slot) s.solved.resize(slot + 1);
        FitScratch::SolvedTrial& known = s.solved[slot];
        known.piece = s.piece;
        known.projected = 0;
        known.degree = p;
        known.x = s.cx;
        known.y = s.cy;
        known.r = s.cr;
        s.current = ncp;
    }

    // Line from the first to the last sample of [a, b] into s.cx/cy/cr (degree 1, 2 points).
    void line(std::size_t a, std::size_t b) { solve(a, b, 1, 2); }

    // Errors of the trial spline in s.c* against samples [a, b]. With early_exit, stops at the
    // first sample beyond a tolerance (the result then only tells pass/fail).
    FitStats measure(std::size_t a, std::size_t b, int p, int ncp, bool early_exit, bool record = false,
                     double cover = std::numeric_limits<double>::infinity()) {
        if (record) s.tp.resize(b - a + 1);
        span_polynomials(p, ncp, s.cx.data(), s.cy.data(), s.cr.data(), s.curve_polys);
        const CurvePolys c{p, ncp, s.curve_polys.data()};
        FitStats st;
        const double tol2 = prm.tolerance_px * prm.tolerance_px;
        double worst2 = 0.0;
        const std::size_t m = b - a + 1;
        // The trial's curve points are those of a kept solve: reuse its recorded projections,
        // or record them if this scan runs over every sample.
        FitScratch::SolvedTrial* known = nullptr;
        if (tparam == s.t.data() && s.current == ncp && s.solved[static_cast<std::size_t>(ncp)].degree == p)
            known = &s.solved[static_cast<std::size_t>(ncp)];
        const bool reuse = known != nullptr && known->projected == s.piece;
        if (known != nullptr && !reuse) {
            known->t.resize(m);
            known->d2.resize(m);
        }
        for (std::size_t i = 0; i < m; ++i) {
            ++s.work;
            Projection pj;
            if (reuse) {
                pj = {known->t[i], known->d2[i], radius_at(c, known->t[i])};
            } else {
                pj = project(c, s.px[a + i], s.py[a + i], tparam[i], 4);
                if (known != nullptr) {
                    known->t[i] = pj.t;
                    known->d2[i] = pj.d2;
                }
            }
            if (record) s.tp[i] = pj.t;
            const double d2 = pj.d2;
            const double er = std::abs(pj.r - s.pr[a + i]);
            if (d2 > worst2) {
                worst2 = d2;
                st.worst_sample = i;
            }
            st.max_radius_error = std::max(st.max_radius_error, er);
            const double deficit = std::sqrt(d2) + s.pr[a + i] - pj.r;
            st.max_coverage_deficit = std::max(st.max_coverage_deficit, deficit);
            if (early_exit && (d2 > tol2 || er > prm.radius_tolerance_px || !(deficit <= cover))) {
                st.max_position_error = std::sqrt(worst2);
                return st;
            }
        }
        st.max_position_error = std::sqrt(worst2);
        if (known != nullptr) known->projected = s.piece;
        return st;
    }

    // Gap of a disc centred at (qx, qy) to the tube of the sample segment [i, i + 1]: the minimum
    // over the segment of |Q - P(u)| - rho(u), rho linear from r_i to r_{i+1}. A disc of radius r at Q
    // lies inside that segment's tube iff r + gap <= 0. The function is convex in u, so the clamped
    // stationary point is the minimum. The per-segment constants come from prepare_segments.
    double segment_gap(double qx, double qy, std::size_t i) const {
        const TubeSegment& g = s.segments[i];
        const double ex = qx - s.px[i], ey = qy - s.py[i];
        if (g.point) return std::sqrt(ex * ex + ey * ey) - g.point_r;
        const double along = ex * g.ux + ey * g.uy, h = std::abs(ex * g.uy - ey * g.ux);
        const double u = std::clamp(along + g.shift * h, g.u_min, g.u_max);
        const double du = u - along;
        return std::sqrt(du * du + h * h) - (s.pr[i] + g.slope * u);
    }

    static constexpr double kDenseSpacing = 0.3;   // px between the curve points checked for excess
    // The search for the smallest conservative count checks every kCoarseFactor-th of those points
    // (each check costs in proportion); only the count it settles on is checked densely.
    static constexpr double kCoarseFactor = 3.0;
    double dense_spacing = kDenseSpacing;          // in use by make_conservative
    // The excess may peak between the checked points (the tube of jagged samples has notches):
    // they are held to the allowance minus this.
    static constexpr double kSamplingMargin = 0.04;
    static constexpr double kExcessSlack = 0.02;   // px of excess left over that still passes
    // Most failing checks had their excess where the pinned end control points carry most of the
    // weight (the interior points cannot make up for it). There the radius of a branch end (not of
    // a split point inside the branch, which the neighbouring piece shares exactly) is lowered too,
    // by at most kEndDrop of the sample's radius; its position stays the sample's, so branches
    // meeting at a junction still meet.
    static constexpr double kEndWeight = 0.5;
    static constexpr double kEndDrop = 0.25;
    static constexpr int kRounds = 2;              // least-squares refits of the radii to the tube

    // Radius of the trial at dense point k.
    double dense_r(std::size_t k, int p) const {
        const double* bs = &s.dense_basis[k * static_cast<std::size_t>(p + 1)];
        const int f = s.dense_first[k];
        double rt = 0.0;
        for (int l = 0; l <= p; ++l) rt += bs[l] * s.cr[f + l];
        return rt;
    }

    // Interior radius control points by least squares on the nd dense points with targets
    // s.target (end points kept); targets are lowered where the result exceeds the allowed radius
    // allow - gap, and the fit repeated (a cheap stand-in for the constrained problem).
    void fit_radius_to_tube(std::size_t nd, int p, int ncp, double allow) {
        const int u = ncp - 2, w = p + 1, last = ncp - 1;
        if (u <= 0) return;
        s.band.assign(static_cast<std::size_t>(u) * w, 0.0);
        for (std::size_t k = 0; k < nd; ++k) {
            const double* bs = &s.dense_basis[k * w];
            const int f = s.dense_first[k];
            for (int l = 0; l <= p; ++l) {
                const int cl = f + l;
                if (cl == 0 || cl == last) continue;
                for (int q = 0; q <= l; ++q) {
                    const int cq = f + q;
                    if (cq == 0 || cq == last) continue;
                    s.band[static_cast<std::size_t>(cl - 1) * w + (l - q)] += bs[l] * bs[q];
                }
            }
        }
        const double lambda = 1e-9 * std::max(1.0, static_cast<double>(nd) / ncp);
        for (int j = 0; j < u; ++j) {
            s.band[static_cast<std::size_t>(j) * w] += 2.0 * lambda;
            if (j > 0) s.band[static_cast<std::size_t>(j) * w + 1] -= lambda;
        }
        factor_band(u, p);
        const double r0 = s.cr[0], r1 = s.cr[last];
        for (int round = 0; round < kRounds; ++round) {
            s.br.assign(u, 0.0);
            for (std::size_t k = 0; k < nd; ++k) {
                const double* bs = &s.dense_basis[k * w];
                const int f = s.dense_first[k];
                double rhs = s.target[k];
                if (f == 0) rhs -= bs[0] * r0;
                if (f + p == last) rhs -= bs[p] * r1;
                for (int l = 0; l <= p; ++l) {
                    const int cl = f + l;
                    if (cl != 0 && cl != last) s.br[cl - 1] += bs[l] * rhs;
                }
            }
            s.br[0] += lambda * r0;
            s.br[u - 1] += lambda * r1;
            solve_band(s.br.data(), u, p);
            for (int j = 0; j < u; ++j)
                if (std::isfinite(s.br[j])) s.cr[j + 1] = static_cast<float>(std::clamp(s.br[j], 0.0, 1e30));
            if (round == kRounds - 1) break;
            bool over = false;
            for (std::size_t k = 0; k < nd; ++k) {
                const double v = dense_r(k, p) - (allow - s.gap[k]);
                if (v > 0.0) {
                    s.target[k] -= v;
                    over = true;
                }
            }
            if (!over) break;
        }
    }

    // Conservative radii (see the header): refits the interior radius control points of the trial
    // in s.c* to the radius of the samples' tube along the curve, then lowers them until no disc at
    // the dense curve points sticks out of the tube by more than the allowance; returns the largest
    // excess (beyond the allowance) left on a disc of positive radius, <= 0 when the trial is
    // conservative. Uses tparam to find the samples near each point.
    double make_conservative(std::size_t a, std::size_t b, int p, int ncp) {
        if (prm.spill_allowance_px < 0.0) return 0.0;
        const std::size_t m = b - a + 1, total = s.px.size();
        double poly = 0.0;
        for (int j = 0; j + 1 < ncp; ++j)
            poly += std::hypot(static_cast<double>(s.cx[j + 1]) - s.cx[j], static_cast<double>(s.cy[j + 1]) - s.cy[j]);
        const double want = std::ceil(poly / dense_spacing);
        const std::size_t nd = static_cast<std::size_t>(std::clamp(
            std::isfinite(want) ? want : 0.0, 4.0 * (ncp - p) + 1.0, 8.0 * static_cast<double>(m) + 16.0));
        const int w = p + 1;
        s.gap.resize(nd);
        s.target.resize(nd);
        s.dense_basis.resize(nd * w);
        s.dense_first.resize(nd);
        // The tube gap at a curve point is the minimum over the sample segments; it is searched
        // from the previous point's best segment, and from the segment whose parameter range holds
        // t (the parameters only roughly locate the nearest samples), moving while it improves. Any
        // segment's tube is a valid container, so a missed minimum only makes the test pessimistic.
        const std::size_t win = static_cast<std::size_t>(std::clamp(std::ceil(2.0 * prm.tolerance_px) + 2.0, 3.0, 32.0));
        std::size_t i = 0, best = a;
        const std::size_t last_segment = total - 2;
        for (std::size_t k = 0; k < nd; ++k) {
            const double t = static_cast<double>(k) / static_cast<double>(nd - 1);
            while (i + 1 < m && tparam[i + 1] <= t) ++i;
            double* bs = &s.dense_basis[k * w];
            const int f = basis_at(t, ncp, p, bs);
            s.dense_first[k] = f;
            double qx = 0.0, qy = 0.0;
            for (int l = 0; l <= p; ++l) {
                qx += bs[l] * s.cx[f + l];
                qy += bs[l] * s.cy[f + l];
            }
            const std::size_t g = std::min(a + i, last_segment);
            double gap = std::numeric_limits<double>::infinity();
            std::size_t arg = g;
            const std::size_t bst = std::min(best, last_segment);
            const std::size_t nstart = (k == 0 || (g > bst ? g - bst : bst - g) > 1) ? 2 : 1;
            const std::size_t starts[2] = {bst, g};
            for (std::size_t si = 0; si < nstart; ++si) {
                const std::size_t start = starts[si];
                // The start and both its neighbours first (independent square roots), then the
                // walk on in the direction that improved: forward first, else backward.
                const double here0 = segment_gap(qx, qy, start);
                const bool can_fwd = start < last_segment, can_back = start > 0;
                const double ahead = can_fwd ? segment_gap(qx, qy, start + 1) : 0.0;
                const double behind = can_back ? segment_gap(qx, qy, start - 1) : 0.0;
                double here = here0;
                std::size_t at = start;
                bool forward = true;
                if (can_fwd) {
                    ++s.work;
                    if (ahead < here0) {
                        here = ahead;
                        at = start + 1;
                    }
                }
                if (at == start && can_back) {
                    ++s.work;
                    if (behind < here0) {
                        here = behind;
                        at = start - 1;
                        forward = false;
                    }
                }
                for (std::size_t step = 2; at != start && step <= win; ++step) {
                    if (forward ? at >= last_segment : at == 0) break;
                    const std::size_t j = forward ? at + 1 : at - 1;
                    const double v = segment_gap(qx, qy, j);
                    ++s.work;
                    if (!(v < here)) break;
                    here = v;
                    at = j;
                }
                if (here < gap) {
                    gap = here;
                    arg = at;
                }
            }
            best = arg;
            s.gap[k] = gap;
            s.target[k] = -gap;
            s.work += 2;
        }
        const double allow = std::max(0.0, prm.spill_allowance_px - kSamplingMargin);
        fit_radius_to_tube(nd, p, ncp, allow);
        double residual = 0.0;
        for (int pass = 0; pass < 3; ++pass) {
            s.lower.assign(ncp, 0.0);
            bool any = false;
            residual = -std::numeric_limits<double>::infinity();
            for (std::size_t k = 0; k < nd; ++k) {
                const double* bs = &s.dense_basis[k * w];
                const int f = s.dense_first[k];
                const double rt = dense_r(k, p);
                const double e = rt + s.gap[k] - allow;
                residual = std::max(residual, std::min(e, rt));
                if (!(e > 0.0)) continue;
                double fixed = 0.0;
                if (f == 0) fixed += bs[0];
                if (f + p == ncp - 1) fixed += bs[p];
                const bool ends = fixed > kEndWeight && ((f == 0 && a == 0) || (f + p == ncp - 1 && b + 1 == total));
                const double need = ends ? e : e / std::max(0.1, 1.0 - fixed);
                for (int l = 0; l <= p; ++l) {
                    const int j = f + l;
                    if ((j == 0 && !(ends && a == 0)) || (j == ncp - 1 && !(ends && b + 1 == total))) continue;
                    s.lower[j] = std::max(s.lower[j], need);
                    any = true;
                }
            }
            if (!any || residual <= 0.0) break;
            for (int j = 1; j + 1 < ncp; ++j)
                if (s.lower[j] > 0.0) s.cr[j] = static_cast<float>(std::max(0.0, s.cr[j] - s.lower[j]));
            for (const int j : {0, ncp - 1}) {  // non-zero only at branch ends
                const double floor_r = (1.0 - kEndDrop) * (j == 0 ? s.pr[a] : s.pr[b]);
                if (s.lower[j] > 0.0) s.cr[j] = static_cast<float>(std::max(floor_r, s.cr[j] - s.lower[j]));
            }
            if (pass == 2) {  // final residual after the last lowering
                residual = -std::numeric_limits<double>::infinity();
                for (std::size_t k = 0; k < nd; ++k) {
                    const double rt = dense_r(k, p);
                    residual = std::max(residual, std::min(rt + s.gap[k] - allow, rt));
                }
            }
        }
        return residual;
    }

    // A trial in s.c* that met the tolerances: make it conservative, then check that it still does
    // (lower radii may uncover samples).
    bool conservative(std::size_t a, std::size_t b, int p, int ncp) {
        if (prm.spill_allowance_px < 0.0) return true;
        if (make_conservative(a, b, p, ncp) > kExcessSlack) return false;
        const double cover = prm.coverage_tolerance_px > 0.0 ? prm.coverage_tolerance_px : prm.tolerance_px;
        const FitStats st = measure(a, b, p, ncp, true, false, cover);
        return ok(st) && st.max_coverage_deficit <= cover;
    }

    bool ok(const FitStats& st) const {
        return st.max_position_error <= prm.tolerance_px && st.max_radius_error <= prm.radius_tolerance_px;
    }

    void emit(int p, const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& r,
              int ncp, std::size_t m) {
        accepted_samples += m;
        ++accepted_pieces;
        out.degree.push_back(static_cast<std::uint8_t>(p));
        out.x.insert(out.x.end(), x.begin(), x.begin() + ncp);
        out.y.insert(out.y.end(), y.begin(), y.begin() + ncp);
        out.r.insert(out.r.end(), r.begin(), r.begin() + ncp);
        out.spline_cp_offset.push_back(static_cast<std::uint32_t>(out.x.size()));
    }

    // Fits samples [a, b] (b > a), splitting when the control-point cap is not enough.
    // `parent_excess` is how many times over the tolerance the enclosing piece was at the cap.
    void piece(std::size_t a, std::size_t b, double parent_excess) {
        const std::size_t m = b - a + 1;
        parametrize(a, b);
        ++s.piece;  // a new set of chord parameters: no kept solve applies
        s.current = -1;
        line(a, b);
        if (m == 2 || (ok(measure(a, b, 1, 2, true)) && conservative(a, b, 1, 2))) {
            emit(1, s.cx, s.cy, s.cr, 2, m);
            return;
        }
        // Degree below the sample count and below the control-point cap (a cap of 2 means lines).
        const int p = static_cast<int>(std::min<std::size_t>(std::min(max_degree, std::max(1, prm.max_control_points - 1)), m - 1));
        const int cap = static_cast<int>(std::min<std::size_t>(
            static_cast<std::size_t>(std::max(prm.max_control_points, p + 1)), m));
        int fail = std::max(2, p);  // largest count known to fail (the line); below p + 1 is invalid
        int good = 0;  // smallest count known to pass the plain tolerances
        FitStats at_cap;
        // The search runs on the plain tolerances; the conservative pass (far costlier) is applied
        // only from its result on (a conservative trial always meets the plain tolerances too).
        const auto attempt = [&](int ncp) {
            solve(a, b, p, ncp);
            const FitStats st = measure(a, b, p, ncp, ncp != cap);
            if (ncp == cap) at_cap = st;
            if (ok(st)) {
                good = ncp;
                return true;
            }
            fail = ncp;
            return false;
        };
        // Halving a piece shrinks a smooth curve's cubic error about 16x; when the enclosing piece
        // was far beyond that, small counts are hopeless here and the cap is tried first.
        int ncp = parent_excess > 32.0 ? cap : std::max(p + 1, 3);
        for (; ncp <= cap; ncp = std::min(cap, 2 * ncp)) {
            if (attempt(ncp) || ncp == cap) break;
        }
        if (good) {
            while (good - fail > 1) attempt(fail + (good - fail) / 2);
            // Conservative search: the plain minimum first, then doubled counts up to the cap, and
            // bisection below the first count that passes (kept in s.k*). Doubling rather than
            // stepping by one matches the counts the all-conservative search chose (node IoU).
            const auto strict = [&](int n) {
                solve(a, b, p, n);
                // No plain check first: conservative() ends with one on the same positions (only
                // radii change), and counts above `good` nearly always pass it. The cap's plain
                // errors are kept: they choose the split when no count is conservative.
                if (n == cap && n != good) {
                    at_cap = measure(a, b, p, n, false);
                    if (!ok(at_cap)) return false;
                }
                if (conservative(a, b, p, n)) {
                    s.kx = s.cx;
                    s.ky = s.cy;
                    s.kr = s.cr;
                    return true;
                }
                return false;
            };
            // Smallest passing count from n0 up (0: none up to the cap); sfail: the largest failing one.
            const auto search = [&](int n0, int& sfail) {
                int spass = 0;
                for (int n = n0; spass == 0; n = std::min(cap, 2 * n)) {
                    if (strict(n)) {
                        spass = n;
                    } else {
                        sfail = n;
                        if (n == cap) break;
                    }
                }
                while (spass != 0 && spass - sfail > 1) {
                    const int mid = sfail + (spass - sfail) / 2;
                    if (strict(mid)) spass = mid; else sfail = mid;
                }
                return spass;
            };
            int sfail = good - 1;
            dense_spacing = kDenseSpacing * kCoarseFactor;
            int spass = search(good, sfail);
            dense_spacing = kDenseSpacing;
            // The dense check of the coarse result (which also leaves its control points in s.k*);
            // when it fails, the search goes on densely from the next count.
            if (spass != 0 && !strict(spass)) {
                sfail = spass;
                spass = spass < cap ? search(spass + 1, sfail) : 0;
            }
            if (spass) {
                // (Retrying one control point fewer with corrected parameters saved 0.4% of the
                // control points on camera for 13% of the fit time: not done.)
                emit(p, s.kx, s.ky, s.kr, spass, m);
                return;
            }
            ncp = cap;
        }
        // Near miss at the cap: corrected parameters may avoid a split.
        if (ncp == cap && cap >= 3 && !ok(at_cap) &&
            at_cap.max_position_error < 3.0 * prm.tolerance_px &&
            at_cap.max_radius_error < 3.0 * prm.radius_tolerance_px && corrected_fit(a, b, p, cap, 1)) {
            emit(p, s.cx, s.cy, s.cr, cap, m);
            return;
        }
        // Much longer than the pieces accepted so far in this branch: cut into chunks of about 1.5x
        // their mean length at once (halving all the way down would cost O(m log m); 1.5x gave
        // fewer control points than 1x or 2x on wiggly test branches).
        if (accepted_pieces > 0) {
            const std::size_t mean = std::max<std::size_t>(2, accepted_samples / accepted_pieces);
            if (m > 4 * mean) {
                const std::size_t k = (2 * m + 3 * mean / 2) / (3 * mean), segs = m - 1;
                std::size_t from = a;
                for (std::size_t c = 1; c <= k; ++c) {
                    const std::size_t to = a + (segs * c) / k;
                    piece(from, to, 0.0);
                    from = to;
                }
                return;
            }
        }
        // Not even the cap suffices (or m is tiny): split at the worst sample of the cap fit, kept
        // within the middle half so the recursion depth stays logarithmic.
        std::size_t split = m / 2;
        double excess = 0.0;
        if (ncp == cap) {
            split = at_cap.worst_sample;
            excess = std::max(at_cap.max_position_error / std::max(prm.tolerance_px, 1e-12),
                              at_cap.max_radius_error / std::max(prm.radius_tolerance_px, 1e-12));
        }
        const std::size_t lo = std::max<std::size_t>(1, m / 4), hi = std::min(m - 2, (3 * m) / 4);
        split = std::clamp(split, lo, std::max(lo, hi));
        piece(a, a + split, excess);
        piece(a + split, b, excess);
    }
};

}  // namespace

void fit_branch(const float* x, const float* y, const float* r, std::size_t n, const FitParams& params,
                FitScratch& scratch, SplineList& out) {
    FitScratch& s = scratch;
    s.px.clear();
    s.py.clear();
    s.pr.clear();
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(r[i])) continue;
        s.px.push_back(x[i]);
        s.py.push_back(y[i]);
        s.pr.push_back(std::max(0.0f, r[i]));
    }
    const std::size_t m = s.px.size();
    if (m == 0) return;
    bool all_same = true;
    for (std::size_t i = 1; i < m && all_same; ++i)
        all_same = s.px[i] == s.px[0] && s.py[i] == s.py[0] && s.pr[i] == s.pr[0];
    if (all_same) {
        out.degree.push_back(0);
        out.x.push_back(static_cast<float>(s.px[0]));
        out.y.push_back(static_cast<float>(s.py[0]));
        out.r.push_back(static_cast<float>(s.pr[0]));
        out.spline_cp_offset.push_back(static_cast<std::uint32_t>(out.x.size()));
        return;
    }
    prepare_segments(s);
    Fitter f{params, s, out, std::clamp(params.max_degree, 1, kMaxSplineDegree)};
    f.piece(0, m - 1, 0.0);
}

FitStats max_fit_error(const SplineList& list, std::size_t first, std::size_t count, const float* x,
                       const float* y, const float* r, std::size_t n, const FitParams& params,
                       int samples_per_span) {
    const double itol = 1.0 / std::max(params.tolerance_px, 1e-12);
    const double irtol = 1.0 / std::max(params.radius_tolerance_px, 1e-12);
    FitStats st;
    samples_per_span = std::max(samples_per_span, 1);
    std::vector<double> d1, d2;
    struct Prepared {
        CurveView c;
        std::size_t d1_off, d2_off;
    };
    std::vector<Prepared> curves;
    for (std::size_t sp = first; sp < first + count && sp < list.size(); ++sp) {
        Prepared pr{};
        pr.c.p = list.degree[sp];
        pr.c.n = list.control_points(sp);
        const std::size_t o = list.spline_cp_offset[sp];
        pr.c.cx = list.x.data() + o;
        pr.c.cy = list.y.data() + o;
        pr.c.cr = list.r.data() + o;
        pr.d1_off = d1.size();
        pr.d2_off = d2.size();
        const int nn = pr.c.n, p = pr.c.p;
        if (p >= 1) {
            d1.resize(d1.size() + 2 * (nn - 1));
            derivative_points(pr.c.cx, pr.c.cy, 1, nn, p, d1.data() + pr.d1_off);
            if (p >= 2) {
                d2.resize(d2.size() + 2 * (nn - 2));
                derivative_points(d1.data() + pr.d1_off, d1.data() + pr.d1_off + 1, 2, nn - 1, p - 1,
                                  d2.data() + pr.d2_off);
            }
        }
        curves.push_back(pr);
    }
    for (auto& pr : curves) {
        pr.c.d1 = d1.data() + pr.d1_off;
        pr.c.d2 = d2.data() + pr.d2_off;
    }
    double worst2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        double best2 = std::numeric_limits<double>::infinity(), best_r = 0.0;
        double best_comb = std::numeric_limits<double>::infinity();
        double best_deficit = std::numeric_limits<double>::infinity();
        for (const Prepared& pr : curves) {
            const int spans = std::max(1, pr.c.n - pr.c.p);
            const int total = spans * samples_per_span;
            const auto at = [&](double t) { return evaluate_spline(pr.c.p, pr.c.cx, pr.c.cy, pr.c.cr, pr.c.n, t); };
            const auto comb = [&](double t) {
                const SplinePoint q = at(t);
                const double d = std::hypot(q.x - x[i], q.y - y[i]) * itol;
                return std::max(d, std::abs(q.r - r[i]) * irtol);
            };
            double bt = 0.0, bd = std::numeric_limits<double>::infinity();
            double ct = 0.0, cd = std::numeric_limits<double>::infinity();
            for (int k = 0; k <= total; ++k) {
                const double t = static_cast<double>(k) / total;
                const SplinePoint q = at(t);
                const double d = (q.x - x[i]) * (q.x - x[i]) + (q.y - y[i]) * (q.y - y[i]);
                if (d < bd) {
                    bd = d;
                    bt = t;
                }
                const double e = std::max(std::sqrt(d) * itol, std::abs(q.r - r[i]) * irtol);
                best_deficit = std::min(best_deficit, std::sqrt(d) + r[i] - q.r);
                if (e < cd) {
                    cd = e;
                    ct = t;
                }
            }
            // Golden-section refinement of the combined error around the best grid point.
            double lo = std::max(0.0, ct - 1.0 / total), hi = std::min(1.0, ct + 1.0 / total);
            constexpr double g = 0.6180339887498949;
            double m1 = hi - g * (hi - lo), m2 = lo + g * (hi - lo);
            double f1 = comb(m1), f2 = comb(m2);
            for (int it = 0; it < 40; ++it) {
                if (f1 < f2) {
                    hi = m2;
                    m2 = m1;
                    f2 = f1;
                    m1 = hi - g * (hi - lo);
                    f1 = comb(m1);
                } else {
                    lo = m1;
                    m1 = m2;
                    f1 = f2;
                    m2 = lo + g * (hi - lo);
                    f2 = comb(m2);
                }
            }
            best_comb = std::min({best_comb, cd, f1, f2});
            const Projection pj = project(pr.c, x[i], y[i], bt, 8);
            // Distances and radii of the oracle come from spt::evaluate_spline (the renderer samples
            // the same curve, from span polynomials equal to it up to rounding).
            const SplinePoint sp = evaluate_spline(pr.c.p, pr.c.cx, pr.c.cy, pr.c.cr, pr.c.n, pj.t);
            const double d2p = (sp.x - x[i]) * (sp.x - x[i]) + (sp.y - y[i]) * (sp.y - y[i]);
            best_deficit = std::min(best_deficit, std::sqrt(d2p) + r[i] - sp.r);
            if (d2p < best2) {
                best2 = d2p;
                best_r = sp.r;
            }
        }
        if (!std::isfinite(best2)) continue;
        if (best2 > worst2) {
            worst2 = best2;
            st.worst_sample = i;
        }
        st.max_radius_error = std::max(st.max_radius_error, std::abs(best_r - r[i]));
        st.max_combined_error = std::max(st.max_combined_error, best_comb);
        st.max_coverage_deficit = std::max(st.max_coverage_deficit, best_deficit);
    }
    st.max_position_error = std::sqrt(worst2);
    return st;
}

}  // namespace spt

// Clamped B-splines with uniform knots, the only kind the container stores: a spline is its
// degree p and control points P_0..P_{n-1} (n > p); the knot vector is p+1 zeros, the
// interior knots k/(n-p) for k = 1..n-p-1, and p+1 ones. Shared by fitting and rendering.
#pragma once

#include <algorithm>
#include <array>
#include <cassert>
#include <cstddef>
#include <vector>

namespace spt {

inline constexpr int kMaxSplineDegree = 3;

struct SplinePoint {
    double x, y, r;
};

// Knot u_i of the uniform clamped vector (i in [0, n + p]).
inline double clamped_knot(int i, int n, int p) {
    if (i <= p) return 0.0;
    if (i >= n) return 1.0;
    return static_cast<double>(i - p) / static_cast<double>(n - p);
}

// Index s of the knot span [u_s, u_{s+1}) holding t, with p <= s <= n - 1.
inline int clamped_span(double t, int n, int p) {
    if (t >= 1.0) return n - 1;
    if (t <= 0.0) return p;
    const int s = p + static_cast<int>(t * static_cast<double>(n - p));
    return std::clamp(s, p, n - 1);
}

// The p+1 non-zero basis functions N_{s-p..s, p}(t) (Cox-de Boor, The NURBS Book A2.2).
inline void clamped_basis(double t, int span, int n, int p, double* out) {
    std::array<double, kMaxSplineDegree + 2> left{}, right{};
    out[0] = 1.0;
    for (int j = 1; j <= p; ++j) {
        left[j] = t - clamped_knot(span + 1 - j, n, p);
        right[j] = clamped_knot(span + j, n, p) - t;
        double saved = 0.0;
        for (int k = 0; k < j; ++k) {
            const double denom = right[k + 1] + left[j - k];
            const double temp = denom != 0.0 ? out[k] / denom : 0.0;
            out[k] = saved + right[k + 1] * temp;
            saved = left[j - k] * temp;
        }
        out[j] = saved;
    }
}

// Power-basis form of the uniform clamped B-spline basis: on span k of a (p, n) spline, the basis
// function of control point k + j is sum_e m[4 j + e] tau^e, tau in [0, 1] across the span. It
// depends only on (p, n), so each thread computes it once per pair (from Cox-de Boor values at
// p + 1 points of the span, Newton form) and every spline of that shape reuses it. The pointer
// stays valid until the next call with a count of 128 or more.
using SpanBasis = std::array<double, 16>;

inline void newton_to_monomial(int p, const double* z, double* d, double* m) {
    for (int j = 1; j <= p; ++j)
        for (int i = p; i >= j; --i) d[i] = (d[i] - d[i - 1]) / (z[i] - z[i - j]);
    m[0] = d[p];
    for (int e = 1; e <= p; ++e) m[e] = 0.0;
    for (int i = p - 1, deg = 0; i >= 0; --i, ++deg) {  // m = m * (tau - z[i]) + d[i]
        for (int e = deg + 1; e >= 1; --e) m[e] = m[e - 1] - z[i] * m[e];
        m[0] = -z[i] * m[0] + d[i];
    }
}

inline const SpanBasis* uniform_span_basis(int p, int n) {
    constexpr int kCachedCounts = 128;
    thread_local std::array<std::vector<std::vector<SpanBasis>>, kMaxSplineDegree + 1> cache;
    thread_local std::vector<SpanBasis> uncached;  // larger counts: the last pair asked for
    thread_local int uncached_p = -1, uncached_n = -1;
    std::vector<SpanBasis>* slot = &uncached;
    if (n < kCachedCounts) {
        auto& by_count = cache[static_cast<std::size_t>(p)];
        if (by_count.empty()) by_count.resize(kCachedCounts);
        slot = &by_count[static_cast<std::size_t>(n)];
        if (!slot->empty()) return slot->data();
    } else if (uncached_p == p && uncached_n == n) {
        return uncached.data();
    } else {
        uncached_p = p;
        uncached_n = n;
    }
    const int spans = n - p;
    slot->assign(static_cast<std::size_t>(spans), SpanBasis{});
    for (int k = 0; k < spans && p == 0; ++k) (*slot)[static_cast<std::size_t>(k)][0] = 1.0;  // piecewise constant
    for (int k = 0; k < spans && p > 0; ++k) {
        const double a = clamped_knot(p + k, n, p), b = clamped_knot(p + k + 1, n, p);
        double z[4], values[4][4];  // values[j][i]: basis j at z[i]
        for (int i = 0; i <= p; ++i) {
            z[i] = static_cast<double>(i) / p;
            double basis[kMaxSplineDegree + 1];
            // The span's own polynomials, also at its right end (t = b belongs to the next span).
            clamped_basis(i == p ? b : a + z[i] * (b - a), p + k, n, p, basis);
            for (int j = 0; j <= p; ++j) values[j][i] = basis[j];
        }
        for (int j = 0; j <= p; ++j) newton_to_monomial(p, z, values[j], &(*slot)[static_cast<std::size_t>(k)][4 * j]);
    }
    return slot->data();
}

// The p + 1 non-zero basis functions at t (like clamped_basis, equal up to rounding) from the
// span polynomials of uniform_span_basis(p, n): a Horner step each instead of Cox-de Boor's
// divisions. Returns the index of the first control point they weight.
inline int basis_from_polys(const SpanBasis* polys, double t, int n, int p, double* out) {
    const int k = clamped_span(t, n, p) - p;
    const double tau = t * static_cast<double>(n - p) - k;
    const double* c = polys[k].data();
    for (int j = 0; j <= p; ++j) {
        double v = c[4 * j + p];
        for (int e = p - 1; e >= 0; --e) v = v * tau + c[4 * j + e];
        out[j] = v;
    }
    return k;
}

// The spline (degree p, n control points) as one polynomial per knot span in the span's local
// parameter tau in [0, 1]: coef[k] holds x, y and r coefficients (4 each, tau^0 first).
inline void span_polynomials(int p, int n, const float* cx, const float* cy, const float* cr,
                             std::vector<std::array<double, 12>>& coef) {
    const int spans = n - p;
    coef.assign(static_cast<std::size_t>(spans), std::array<double, 12>{});
    const SpanBasis* basis = uniform_span_basis(p, n);
    for (int k = 0; k < spans; ++k) {
        double* c = coef[static_cast<std::size_t>(k)].data();
        const double* m = basis[k].data();
        for (int j = 0; j <= p; ++j)
            for (int e = 0; e <= p; ++e) {
                c[e] += m[4 * j + e] * cx[k + j];
                c[4 + e] += m[4 * j + e] * cy[k + j];
                c[8 + e] += m[4 * j + e] * cr[k + j];
            }
    }
}

// Point of the spline at t in [0, 1]; cx/cy/cr hold n control points.
inline SplinePoint evaluate_spline(int degree, const float* cx, const float* cy, const float* cr,
                                   int n, double t) {
    assert(n > degree && degree >= 0 && degree <= kMaxSplineDegree);
    std::array<double, kMaxSplineDegree + 1> basis{};
    const int span = clamped_span(t, n, degree);
    clamped_basis(t, span, n, degree, basis.data());
    SplinePoint p{0, 0, 0};
    for (int k = 0; k <= degree; ++k) {
        const int i = span - degree + k;
        p.x += basis[k] * cx[i];
        p.y += basis[k] * cy[i];
        p.r += basis[k] * cr[i];
    }
    return p;
}

}  // namespace spt

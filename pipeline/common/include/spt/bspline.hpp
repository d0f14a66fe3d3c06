// Clamped B-splines with uniform knots, the only kind the container stores: a spline is its
// degree p and control points P_0..P_{n-1} (n > p); the knot vector is p+1 zeros, the
// interior knots k/(n-p) for k = 1..n-p-1, and p+1 ones. Shared by fitting and rendering.
#pragma once

#include <algorithm>
#include <array>
#include <cassert>
#include <cstddef>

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

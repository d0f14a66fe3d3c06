// Internal: the exact disc predicate and the span-based union of discs.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "spt/render.hpp"

namespace spt::detail {

// A usable disc: finite centre and squared radius, r + 0.5 >= 0.
inline bool disc_valid(const SplinePoint& s, double& R, double& R2) {
    R = s.r + 0.5;
    R2 = R * R;
    return std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(R2) && R >= 0.0;
}

// The one predicate every renderer uses: (px - x)^2 + dy2 <= R2 with dy2 = (py - y)^2.
inline bool covers(double px, double x, double dy2, double R2) {
    const double dx = px - x;
    return dx * dx + dy2 <= R2;
}

inline double clampd(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

// Inclusive integer range [lo, hi] of a disc along one axis (with one pixel of slack that the
// exact predicate trims), intersected with [clip_lo, clip_hi]; false if empty.
inline bool disc_range(double c, double R, int clip_lo, int clip_hi, int& lo, int& hi) {
    // Truncation after clamping (no floor/ceil): truncation is within 1 of floor/ceil, and
    // the 2 pixels of slack keep the range conservative.
    const double vl = clampd(c - R, clip_lo - 4.0, clip_hi + 4.0);
    const double vh = clampd(c + R, clip_lo - 4.0, clip_hi + 4.0);
    lo = std::max(static_cast<int>(vl) - 2, clip_lo);
    hi = std::min(static_cast<int>(vh) + 2, clip_hi);
    return lo <= hi;
}

// Covered pixels of row py (dy2 = (py - y)^2) of disc (x, R2) within [lo, hi]: [xl, xr].
inline bool row_span(double x, double dy2, double R2, int lo, int hi, int& xl, int& xr) {
    if (dy2 > R2) return false;
    // The covered set is an interval around the integer nearest x (rounding is monotone).
    const double c = clampd(std::floor(x + 0.5), lo, hi);
    if (!covers(c, x, dy2, R2)) return false;
    const double h = std::sqrt(R2 - dy2);
    double l = clampd(std::ceil(x - h), lo, c);
    while (!covers(l, x, dy2, R2)) l += 1.0;
    while (l > lo && covers(l - 1.0, x, dy2, R2)) l -= 1.0;
    double r = clampd(std::floor(x + h), c, hi);
    while (!covers(r, x, dy2, R2)) r -= 1.0;
    while (r < hi && covers(r + 1.0, x, dy2, R2)) r += 1.0;
    xl = static_cast<int>(l);
    xr = static_cast<int>(r);
    return true;
}

inline constexpr int kRowBlock = 64;

// Fast, usually-decisive span: when both chord ends x -/+ h are farther from an integer than
// every rounding error of h and of the predicate (both ~1e-16 * R2 / h; eps covers them with a
// wide margin for h >= 0.01), truncation gives the exact covered range. Returns false when
// undecided (then row_span decides); on true, xl > xr means the clipped span is empty.
inline bool fast_span(double x, double h, double eps, int lo, int hi, int& xl, int& xr) {
    if (!(h >= 0.01)) return false;
    const double tl = x - h, tr = x + h;
    if (!(tl > -1e9 && tr < 1e9)) return false;
    const auto il = static_cast<long long>(tl), ir = static_cast<long long>(tr);  // truncation
    const double fl = static_cast<double>(il), fr = static_cast<double>(ir);
    const double cl = tl > fl ? fl + 1.0 : fl;  // ceil(tl)
    const double frr = tr < fr ? fr - 1.0 : fr;  // floor(tr)
    const double margin = std::min(std::min(cl - tl, tl - (cl - 1.0)), std::min(tr - frr, (frr + 1.0) - tr));
    if (!(margin > eps)) return false;
    const double lc = std::max(cl, static_cast<double>(lo));
    const double rc = std::min(frr, static_cast<double>(hi));
    if (lc > rc) {
        xl = 1;
        xr = 0;
        return true;
    }
    xl = static_cast<int>(lc);
    xr = static_cast<int>(rc);
    return true;
}

// Union of the sample discs within `clip`. Calls emit(y, x_begin, x_end) for every maximal
// run of covered pixels, rows in ascending order, runs left to right. Returns false if the
// discs miss the clip entirely.
template <class Emit>
bool raster_runs(const std::vector<SplinePoint>& samples, const PixelRect& clip,
                 std::vector<std::int32_t>& diff, Emit&& emit) {
    if (clip.empty()) return false;
    int bx0 = clip.x1, by0 = clip.y1, bx1 = clip.x0 - 1, by1 = clip.y0 - 1;  // inclusive
    for (const SplinePoint& s : samples) {
        double R, R2;
        if (!disc_valid(s, R, R2)) continue;
        int xl, xh, yl, yh;
        if (!disc_range(s.x, R, clip.x0, clip.x1 - 1, xl, xh)) continue;
        if (!disc_range(s.y, R, clip.y0, clip.y1 - 1, yl, yh)) continue;
        bx0 = std::min(bx0, xl);
        bx1 = std::max(bx1, xh);
        by0 = std::min(by0, yl);
        by1 = std::max(by1, yh);
    }
    if (bx1 < bx0 || by1 < by0) return false;
    const std::size_t bw = static_cast<std::size_t>(bx1 - bx0 + 1);
    const std::size_t stride = bw + 1;
    const std::size_t bh = static_cast<std::size_t>(by1 - by0 + 1);
    // Rows are zeroed lazily when first touched, and untouched rows are skipped, so the cost
    // is spans + touched rows * width rather than the whole bbox.
    if (diff.size() < stride * bh + bh) diff.resize(stride * bh + bh);
    std::int32_t* touched = diff.data() + stride * bh;
    std::fill_n(touched, bh, 0);
    bool any = false;
    const SplinePoint* prev = nullptr;
    for (const SplinePoint& s : samples) {
        if (prev != nullptr && prev->x == s.x && prev->y == s.y && prev->r == s.r) continue;
        prev = &s;
        double R, R2;
        if (!disc_valid(s, R, R2)) continue;
        int yl, yh;
        if (!disc_range(s.y, R, by0, by1, yl, yh)) continue;
        // Chord half-widths of a block of rows at once (vectorizable), then the spans.
        const double eps = 1e-10 * (R2 + std::abs(s.x) + 1.0);
        for (int block = yl; block <= yh; block += kRowBlock) {
            const int m = std::min(kRowBlock, yh - block + 1);
            double hs[kRowBlock], dys[kRowBlock];
            for (int k = 0; k < m; ++k) {
                const double dy = static_cast<double>(block + k) - s.y;
                const double dy2 = dy * dy;
                dys[k] = dy2;
                hs[k] = std::sqrt(std::max(R2 - dy2, 0.0));
            }
            for (int k = 0; k < m; ++k) {
                const double dy2 = dys[k];
                if (dy2 > R2) continue;
                int xl, xr;
                if (!fast_span(s.x, hs[k], eps, bx0, bx1, xl, xr)) {
                    if (!row_span(s.x, dy2, R2, bx0, bx1, xl, xr)) continue;
                } else if (xl > xr) {
                    continue;
                }
                const std::size_t j = static_cast<std::size_t>(block + k - by0);
                std::int32_t* row = diff.data() + j * stride;
                if (touched[j] == 0) {
                    touched[j] = 1;
                    std::fill_n(row, stride, 0);
                }
                ++row[xl - bx0];
                --row[xr - bx0 + 1];
                any = true;
            }
        }
    }
    if (!any) return false;
    for (std::size_t j = 0; j < bh; ++j) {
        if (touched[j] == 0) continue;
        const std::int32_t* row = diff.data() + j * stride;
        std::int32_t sum = 0;
        std::size_t start = 0;
        bool in = false;
        for (std::size_t i = 0; i < bw; ++i) {
            sum += row[i];
            const bool now = sum > 0;
            if (now != in) {
                if (now) {
                    start = i;
                } else {
                    emit(by0 + static_cast<int>(j), bx0 + static_cast<int>(start), bx0 + static_cast<int>(i));
                }
                in = now;
            }
        }
        if (in) emit(by0 + static_cast<int>(j), bx0 + static_cast<int>(start), bx0 + static_cast<int>(bw));
    }
    return true;
}

}  // namespace spt::detail

// Internal: the exact disc predicate and the span-based union of discs.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "spt/render.hpp"

namespace spt::detail {

// Throws spt::Error(kExitData) unless node's spline and control-point offsets are in range.
void check_node(const Splines& splines, std::uint32_t node);

// Splines [first, last) of `node` (a sub-range of its own splines), sampled for `view` as
// sample_node with a view does, and those that cannot reach `clip` (within the view: a region
// being re-rendered, a pixel being located) left out whole, which changes no other spline's
// samples. The samples of a node are those of its spline ranges in order. Splines with
// skip[s - first] != 0 are left out (skip may be null).
void sample_node_splines(const Splines& splines, std::uint32_t node, std::uint32_t first, std::uint32_t last,
                         double max_spacing_px, const PixelRect& view, const PixelRect& clip,
                         std::vector<SplinePoint>& out, const std::uint8_t* skip = nullptr);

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
[[gnu::always_inline]] inline bool disc_range(double c, double R, int clip_lo, int clip_hi, int& lo, int& hi) {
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

// One span [l, r] (inclusive, relative to the bbox) of bbox row j.
struct RowSpan {
    std::int32_t j, l, r;
};

// Spans set aside (replaced as their row's current span by a disjoint one), as three arrays
// that the row kernels append to; `count` of them are in use, and there is room for at least
// one disc's rows plus kRowPad more (reserve_for before each disc).
struct AsideSpans {
    std::vector<std::int32_t> j, l, r;
    std::size_t count = 0;
    void reserve_for(std::size_t rows) {
        if (count + rows + 16 > j.size()) {
            const std::size_t size = 2 * (count + rows + 16);
            j.resize(size);
            l.resize(size);
            r.resize(size);
        }
    }
    void push(std::int32_t row, std::int32_t left, std::int32_t right) {
        j[count] = row;
        l[count] = left;
        r[count] = right;
        ++count;
    }
};

// One disc's rows [yl, yh] against the current spans of a bbox whose row py is index
// py - by0 and whose columns [lo, hi] = [bx0, bx1] are stored relative to bx0 (as doubles:
// small integers, exact).
struct DiscRows {
    double x, y, R2, eps, lo, hi;
    int bx0, by0, yl, yh;
};

// The common case of every row, several rows at a time where the CPU allows: a row whose
// chord fast_span decides is merged into its row's current span when it touches it (or finds
// it empty), and otherwise replaces it, the old span going to `aside`. The undecided rows
// are written to `special` (room for yh - yl + kRowPad) for the exact scalar path; returns
// their count. Sets `any` if a row added pixels. Reads and writes up to 7 entries past the last
// row of cur_l / cur_r (callers pad them by kRowPad). With the scalar row kernel
// (set_row_kernel) every row is handed back.
int merge_disc_rows(const DiscRows& d, double* cur_l, double* cur_r, std::int32_t* special, AsideSpans& aside,
                    bool& any);

inline constexpr std::size_t kRowPad = 8;

// Union of the sample discs within `clip`. Calls emit(y, x_begin, x_end) for every maximal
// run of covered pixels, rows in ascending order, runs left to right. Returns false if the
// discs miss the clip entirely.
//
// Every bbox row keeps one "current" span; a disc row overlapping or touching it extends it,
// otherwise the current span is set aside in a list and replaced. At the end the set-aside
// and current spans are sorted and merged per row. Cost: disc rows + spans log spans, with
// no per-pixel work. `rows` is scratch (two doubles per bbox row, plus padding).
template <class Emit>
bool raster_runs(const std::vector<SplinePoint>& samples, const PixelRect& clip,
                 std::vector<double>& rows, Emit&& emit) {
    if (clip.empty()) return false;
    int bx0 = clip.x1, by0 = clip.y1, bx1 = clip.x0 - 1, by1 = clip.y0 - 1;  // inclusive
    // The discs that can reach the clip, with their rows: the bbox is their union, so their
    // clip rows are also their bbox rows. A repeat of the previous sample adds nothing.
    struct Disc {
        const SplinePoint* s;
        double R2;
        int yl, yh;
    };
    thread_local std::vector<Disc> discs;
    discs.clear();
    const SplinePoint* prev = nullptr;
    for (const SplinePoint& s : samples) {
        if (prev != nullptr && prev->x == s.x && prev->y == s.y && prev->r == s.r) continue;
        prev = &s;
        double R, R2;
        if (!disc_valid(s, R, R2)) continue;
        int xl, xh, yl, yh;
        if (!disc_range(s.x, R, clip.x0, clip.x1 - 1, xl, xh)) continue;
        if (!disc_range(s.y, R, clip.y0, clip.y1 - 1, yl, yh)) continue;
        discs.push_back({&s, R2, yl, yh});
        bx0 = std::min(bx0, xl);
        bx1 = std::max(bx1, xh);
        by0 = std::min(by0, yl);
        by1 = std::max(by1, yh);
    }
    if (bx1 < bx0 || by1 < by0) return false;
    const std::size_t bh = static_cast<std::size_t>(by1 - by0 + 1);
    constexpr double kNone = 1 << 30;
    rows.resize(2 * (bh + kRowPad));
    double* cur_l = rows.data();  // current span per row (empty: l > r)
    double* cur_r = rows.data() + bh + kRowPad;
    std::fill_n(cur_l, bh + kRowPad, kNone);
    std::fill_n(cur_r, bh + kRowPad, -kNone);
    thread_local std::vector<std::int32_t> special;
    special.resize(bh + kRowPad);
    thread_local AsideSpans aside;
    aside.count = 0;
    bool any = false;
    for (const Disc& disc : discs) {
        const SplinePoint& s = *disc.s;
        const double R2 = disc.R2;
        const double eps = 1e-10 * (R2 + std::abs(s.x) + 1.0);
        const DiscRows d{s.x, s.y, R2, eps, static_cast<double>(bx0), static_cast<double>(bx1), bx0, by0, disc.yl, disc.yh};
        aside.reserve_for(static_cast<std::size_t>(disc.yh - disc.yl) + 1 + kRowPad);
        const int ns = merge_disc_rows(d, cur_l, cur_r, special.data(), aside, any);
        // The exact path: the chord by fast_span or else row_span, merged or set aside.
        for (int t = 0; t < ns; ++t) {
            const int py = special[static_cast<std::size_t>(t)];
            const double dy = static_cast<double>(py) - s.y;
            const double dy2 = dy * dy;
            if (dy2 > R2) continue;
            const std::size_t j = static_cast<std::size_t>(py - by0);
            int xl, xr;
            if (!fast_span(s.x, std::sqrt(R2 - dy2), eps, bx0, bx1, xl, xr)) {
                if (!row_span(s.x, dy2, R2, bx0, bx1, xl, xr)) continue;
            } else if (xl > xr) {
                continue;
            }
            const double sl = xl - bx0, sr = xr - bx0;
            any = true;
            double& l = cur_l[j];
            double& r = cur_r[j];
            if (sl <= r + 1 && sr >= l - 1) {
                l = std::min(l, sl);
                r = std::max(r, sr);
            } else {
                if (l <= r)
                    aside.push(static_cast<std::int32_t>(j), static_cast<std::int32_t>(l), static_cast<std::int32_t>(r));
                l = sl;
                r = sr;
            }
        }
    }
    if (!any) return false;
    auto current = [&](std::size_t j, std::int32_t& l, std::int32_t& r) {
        l = static_cast<std::int32_t>(cur_l[j]);
        r = static_cast<std::int32_t>(cur_r[j]);
        return l <= r;
    };
    if (aside.count == 0) {
        for (std::size_t j = 0; j < bh; ++j) {
            std::int32_t l, r;
            if (current(j, l, r)) emit(by0 + static_cast<int>(j), bx0 + l, bx0 + r + 1);
        }
        return true;
    }
    // Rows with set-aside spans: bucket them by row (counting sort), then sort each row's few
    // spans by l and merge.
    thread_local std::vector<std::uint32_t> first;
    thread_local std::vector<RowSpan> sorted;
    first.assign(bh + 1, 0);
    for (std::size_t k = 0; k < aside.count; ++k) ++first[static_cast<std::size_t>(aside.j[k]) + 1];
    for (std::size_t j = 0; j < bh; ++j) first[j + 1] += first[j];
    sorted.resize(aside.count);
    {
        thread_local std::vector<std::uint32_t> fill;
        fill.assign(first.begin(), first.end() - 1);
        for (std::size_t k = 0; k < aside.count; ++k)
            sorted[fill[static_cast<std::size_t>(aside.j[k])]++] = {aside.j[k], aside.l[k], aside.r[k]};
    }
    for (std::size_t j = 0; j < bh; ++j) {
        std::int32_t ql, qr;
        const bool has_cur = current(j, ql, qr);
        RowSpan* b = sorted.data() + first[j];
        RowSpan* e = sorted.data() + first[j + 1];
        if (b == e) {
            if (has_cur) emit(by0 + static_cast<int>(j), bx0 + ql, bx0 + qr + 1);
            continue;
        }
        std::sort(b, e, [](const RowSpan& u, const RowSpan& v) { return u.l < v.l; });
        std::int32_t l = b->l, r = b->r;
        bool cur_done = !has_cur;
        auto take = [&](std::int32_t sl, std::int32_t sr) {
            if (sl <= r + 1) {
                r = std::max(r, sr);
            } else {
                emit(by0 + static_cast<int>(j), bx0 + l, bx0 + r + 1);
                l = sl;
                r = sr;
            }
        };
        if (!cur_done && ql < l) {  // the current span comes first
            std::swap(l, ql);
            std::swap(r, qr);
        }
        for (++b; b != e; ++b) {
            if (!cur_done && ql <= b->l) {
                take(ql, qr);
                cur_done = true;
            }
            take(b->l, b->r);
        }
        if (!cur_done) take(ql, qr);
        emit(by0 + static_cast<int>(j), bx0 + l, bx0 + r + 1);
    }
    return true;
}

}  // namespace spt::detail

namespace spt::detail {

// One disc's rows for the front-to-back painter: centre (x, y), squared radius R2, fast_span's
// eps, clip columns [lo, hi] (absolute, integers as doubles), rows [yl, yh] (absolute).
struct DiscSpan {
    double x, y, R2, eps, lo, hi;
    int yl, yh;
    int wl, wh;  // the 64-pixel words (relative to lo) that the disc's columns can reach
};

// Coverage of a clip for the front-to-back painter: one bit per pixel, column-word major (bit b
// of word bits[w * col_stride + j] is pixel 64 w + b of clip row j, so that eight consecutive
// rows of a word are adjacent; col_stride leaves 8 rows of padding), and per pixel the key of
// the first node that covered it (row-major, key_stride per row). y0 is the clip's first row.
struct CoverageView {
    std::uint64_t* bits;
    std::size_t col_stride;
    std::uint32_t* keys;
    std::size_t key_stride;
    int y0;
};

// Gives every pixel of the samples' discs within `clip` that no earlier call covered to `key`,
// and marks it covered. Spans are exact: fast_span where it decides, row_span otherwise. Uses
// the row kernel that set_row_kernel selects (all give the same pixels).
void paint_samples(const SplinePoint* samples, std::size_t count, const PixelRect& clip, const CoverageView& cov,
                   std::uint32_t key);

}  // namespace spt::detail

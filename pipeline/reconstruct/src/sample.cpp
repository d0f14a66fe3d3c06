// Dense spline sampling and conservative node bboxes.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "raster_core.hpp"
#include "spt/errors.hpp"
#include "spt/render.hpp"

namespace spt {

namespace {

SplinePoint control_point(const float* cx, const float* cy, const float* cr, int i) { return {cx[i], cy[i], cr[i]}; }

double dist2_xy(const SplinePoint& a, const SplinePoint& b) {
    const double dx = a.x - b.x, dy = a.y - b.y;
    return dx * dx + dy * dy;
}

// The spline as one polynomial per knot span in a local parameter (power basis). Evaluating it
// costs a Horner step per coordinate instead of a Cox-de Boor recursion.
struct SpanPolys {
    int degree = 0, n = 0;
    double inv_span = 0.0;                         // spans per unit of t
    std::vector<std::array<double, 12>> coef;      // per span: x, y, r coefficients (4 each)

    void build(int p, const float* cx, const float* cy, const float* cr, int count) {
        degree = p;
        n = count;
        inv_span = static_cast<double>(count - p);
        span_polynomials(p, count, cx, cy, cr, coef);
    }

    // Span index and local parameter of t.
    int locate(double t, double& tau) const {
        const int k = clamped_span(t, n, degree) - degree;
        tau = t * inv_span - k;
        return k;
    }

    // |dC/dt| in (x, y) at t.
    double speed(double t) const {
        double tau;
        const double* c = coef[static_cast<std::size_t>(locate(t, tau))].data();
        double dx = degree * c[degree], dy = degree * c[4 + degree];
        for (int e = degree - 1; e >= 1; --e) {
            dx = dx * tau + e * c[e];
            dy = dy * tau + e * c[4 + e];
        }
        return std::sqrt(dx * dx + dy * dy) * inv_span;
    }

    // The point at t and its squared (x, y) speed |dC/dt|^2, from one span lookup.
    SplinePoint eval_speed2(double t, double& speed2) const {
        double tau;
        const double* c = coef[static_cast<std::size_t>(locate(t, tau))].data();
        double x = c[degree], y = c[4 + degree], r = c[8 + degree];
        double dx = degree * c[degree], dy = degree * c[4 + degree];
        for (int e = degree - 1; e >= 0; --e) {
            x = x * tau + c[e];
            y = y * tau + c[4 + e];
            r = r * tau + c[8 + e];
            if (e >= 1) {
                dx = dx * tau + e * c[e];
                dy = dy * tau + e * c[4 + e];
            }
        }
        speed2 = (dx * dx + dy * dy) * (inv_span * inv_span);
        return {x, y, r};
    }

    SplinePoint eval(double t) const {
        double tau;
        const double* c = coef[static_cast<std::size_t>(locate(t, tau))].data();
        double x = c[degree], y = c[4 + degree], r = c[8 + degree];
        for (int e = degree - 1; e >= 0; --e) {
            x = x * tau + c[e];
            y = y * tau + c[4 + e];
            r = r * tau + c[8 + e];
        }
        return {x, y, r};
    }
};

// Largest allowed (x, y) gap between consecutive samples. With depth == 0 it is max_px; with
// depth > 0 it grows with the local disc radius R = r + 0.5 as sqrt(8 depth R): discs d apart
// leave scallops of depth ~ d^2 / (8 R) in the union's edge, so thick parts of a branch need
// far fewer discs than thin ones (and a branch tapering to a point keeps its thick end cheap).
struct Spacing {
    double max_px;
    double depth;
    double at(double r) const {
        if (!(depth > 0.0)) return max_px;
        const double s = std::sqrt(8.0 * depth * std::max(0.0, r + 0.5));
        return s > max_px ? s : max_px;  // also max_px for a non-finite r
    }
    // at(min r)^2, without the square root.
    double gap2(const SplinePoint& a, const SplinePoint& b) const {
        const double floor2 = max_px * max_px;
        if (!(depth > 0.0)) return floor2;
        const double s2 = 8.0 * depth * std::max(0.0, std::min(a.r, b.r) + 0.5);
        return s2 > floor2 ? s2 : floor2;  // also the floor for a non-finite r
    }
};

// Emits the samples strictly after `a` up to and including `b` (t in (ta, tb]), bisecting
// while two consecutive samples are farther apart than the spacing allows.
template <class Eval>
struct Refiner {
    const Eval& eval;
    const Spacing& spacing;
    std::vector<SplinePoint>& out;
    bool straight = false;  // a segment with a linear radius: its midpoints never bulge
    std::size_t budget = kMaxSamplesPerSpline - 1;

    void refine(double ta, const SplinePoint& a, double tb, const SplinePoint& b, int depth) {
        if (budget == 0) return;
        if (depth < 40) {
            const double d2 = dist2_xy(a, b);
            const double tm = 0.5 * (ta + tb);
            bool split = d2 > spacing.gap2(a, b);
            SplinePoint m{};
            bool have = false;
            if (!split && !straight && spacing.depth > 0.0 && d2 > 1.0) {
                m = eval(tm);
                have = true;
                const double ex = m.x - 0.5 * (a.x + b.x), ey = m.y - 0.5 * (a.y + b.y);
                split = std::abs(m.r - 0.5 * (a.r + b.r)) > spacing.depth ||
                        ex * ex + ey * ey > spacing.depth * spacing.depth;
            }
            if (split) {
                if (!have) m = eval(tm);
                refine(ta, a, tm, m, depth + 1);
                refine(tm, m, tb, b, depth + 1);
                return;
            }
        }
        out.push_back(b);
        --budget;
    }
};

// Walks a curve of arc length `length` from `first` (t = 0) to `last` (t = 1): the next target
// lies 0.9 * spacing(local r) further on (at most `cap`), and t_of(arc length) maps it to the
// parameter. The last step ends exactly at `last`.
template <class Eval, class TOf>
void walk(const Eval& eval, TOf&& t_of, double length, double cap, const SplinePoint& first,
          const SplinePoint& last, const Spacing& spacing, std::vector<SplinePoint>& out) {
    Refiner<Eval> refiner{eval, spacing, out, true};
    out.push_back(first);
    SplinePoint prev = first;
    double tprev = 0.0, pos = 0.0;
    const bool finite = std::isfinite(length) && length > 0.0;
    for (std::size_t i = 0; finite && i + 1 < kMaxSamplesPerSpline; ++i) {
        const double step = std::min(cap, 0.9 * spacing.at(prev.r));
        if (!(step > 0.0) || pos + step >= length) break;
        pos += step;
        const double t = std::clamp(t_of(pos), tprev, 1.0);
        const SplinePoint p = eval(t);
        refiner.refine(tprev, prev, t, p, 0);
        prev = p;
        tprev = t;
    }
    refiner.refine(tprev, prev, 1.0, last, 0);
}

// Culling against the view (the rectangle whose pixels are wanted): every disc of a piece of a
// spline lies in the box of the piece's Bezier control points widened by their largest
// R = r + 0.5, since x, y and r are convex combinations of them. A piece whose widened box
// misses the view (with spline_misses' pixel of slack) draws nothing there and is not sampled:
// a shape moved or stretched far off the image then costs what its visible part costs.
struct TRange {
    int span;
    double a, b;  // the part [a, b] of knot span `span`, in its local parameter tau
};
constexpr int kCullDepth = 6;          // pieces down to 1/64 of a knot span
constexpr int kMaxCullDepth = 50;      // longer pieces crossing the view's edge, further (tau stays exact)
constexpr double kKeepExtent = 16.0;   // a piece this short is kept whole (halving it saves nothing)
constexpr double kCullMargin = 64.0;   // control points this close to the view: no culling

using Bezier = std::array<SplinePoint, kMaxSplineDegree + 1>;

struct PieceBox {
    double xmin, xmax, ymin, ymax, rmax;
};

PieceBox piece_box(const Bezier& b, int p) {
    PieceBox box{b[0].x, b[0].x, b[0].y, b[0].y, b[0].r};
    for (std::size_t i = 1; i <= static_cast<std::size_t>(p); ++i) {
        box.xmin = std::min(box.xmin, b[i].x);
        box.xmax = std::max(box.xmax, b[i].x);
        box.ymin = std::min(box.ymin, b[i].y);
        box.ymax = std::max(box.ymax, b[i].y);
        box.rmax = std::max(box.rmax, b[i].r);
    }
    return box;
}

bool box_misses(const PieceBox& box, const PixelRect& view) {
    const double R = box.rmax + 0.5;
    if (R < 0.0) return true;
    // The pixel of slack, and the rounding of the Bezier points, which grows with their size.
    const double magnitude = std::max({std::abs(box.xmin), std::abs(box.xmax), std::abs(box.ymin), std::abs(box.ymax), R});
    const double reach = R + 1.0 + 1e-13 * magnitude;
    return box.xmax + reach < view.x0 || box.xmin - reach > view.x1 - 1 || box.ymax + reach < view.y0 ||
           box.ymin - reach > view.y1 - 1;
}

bool box_inside(const PieceBox& box, const PixelRect& view) {
    return box.xmin >= view.x0 && box.xmax <= view.x1 - 1 && box.ymin >= view.y0 && box.ymax <= view.y1 - 1;
}

void keep_range(int span, double a, double b, std::vector<TRange>& out) {
    if (!out.empty() && out.back().span == span && out.back().b == a)
        out.back().b = b;
    else
        out.push_back({span, a, b});
}

// b split at tau (de Casteljau): the parts on [0, tau] and [tau, 1].
void split_bezier(const Bezier& b, int p, double tau, Bezier& left, Bezier& right) {
    Bezier w = b;
    left[0] = w[0];
    right[static_cast<std::size_t>(p)] = w[static_cast<std::size_t>(p)];
    for (int level = 1; level <= p; ++level) {
        for (int i = 0; i + level <= p; ++i) {
            SplinePoint& u = w[static_cast<std::size_t>(i)];
            const SplinePoint& v = w[static_cast<std::size_t>(i) + 1];
            u = {u.x + tau * (v.x - u.x), u.y + tau * (v.y - u.y), u.r + tau * (v.r - u.r)};
        }
        left[static_cast<std::size_t>(level)] = w[0];
        right[static_cast<std::size_t>(p - level)] = w[static_cast<std::size_t>(p - level)];
    }
}

// The parts of piece b (tau in [t0, t1] of knot span `span`) that may reach the view, by halving.
void visible_pieces(const Bezier& b, int p, int span, double t0, double t1, int depth, const PixelRect& view,
                    std::vector<TRange>& out) {
    const PieceBox box = piece_box(b, p);
    if (box_misses(box, view)) return;
    // Kept once inside the view or short; halving stops at 1/64 of a span unless the piece is
    // still longer than the view and than its own discs (a piece kept is sampled whole; discs
    // larger than the piece may all reach the view, and then halving would find nothing to
    // leave out).
    const double extent = std::max(box.xmax - box.xmin, box.ymax - box.ymin);
    const double side = std::max(static_cast<double>(view.x1) - view.x0, static_cast<double>(view.y1) - view.y0);
    const bool small = !(extent > side) || box.rmax + 0.5 >= extent;
    if (box_inside(box, view) || !(extent > kKeepExtent) || depth == kMaxCullDepth || (depth >= kCullDepth && small)) {
        keep_range(span, t0, t1, out);
        return;
    }
    Bezier left{}, right{};
    split_bezier(b, p, 0.5, left, right);
    const double tm = 0.5 * (t0 + t1);
    visible_pieces(left, p, span, t0, tm, depth + 1, view, out);
    visible_pieces(right, p, span, tm, t1, depth + 1, view, out);
}

// False when the whole spline is to be sampled, as it is in the usual case: every control point
// within kCullMargin of the view. A non-finite control point proves nothing either.
bool may_cull(const float* cx, const float* cy, const float* cr, int n, const PixelRect* view) {
    if (view == nullptr || view->empty()) return false;
    bool near = true;
    for (int i = 0; i < n; ++i) {
        if (!std::isfinite(cx[i]) || !std::isfinite(cy[i]) || !std::isfinite(cr[i])) return false;
        near = near && cx[i] >= view->x0 - kCullMargin && cx[i] <= view->x1 - 1 + kCullMargin &&
               cy[i] >= view->y0 - kCullMargin && cy[i] <= view->y1 - 1 + kCullMargin;
    }
    return !near;
}

bool is_whole(const std::vector<TRange>& ranges, int spans) {
    return static_cast<int>(ranges.size()) == spans &&
           std::all_of(ranges.begin(), ranges.end(), [](const TRange& r) { return r.a == 0.0 && r.b == 1.0; });
}

// Span k's polynomial (power basis, tau^0 first: x, y, r at 0, 4, 8) as Bezier control points:
// b_i = sum_{e <= i} C(i, e) / C(p, e) c_e.
Bezier span_bezier(int p, const std::array<double, 12>& c) {
    Bezier b{};
    for (int i = 0; i <= p; ++i) {
        double v[3] = {0.0, 0.0, 0.0}, weight = 1.0;  // C(i, e) / C(p, e), from e = 0
        for (int e = 0; e <= i; ++e) {
            for (int d = 0; d < 3; ++d) v[d] += weight * c[static_cast<std::size_t>(4 * d + e)];
            if (e < i) weight = weight * (i - e) / (p - e);
        }
        b[static_cast<std::size_t>(i)] = {v[0], v[1], v[2]};
    }
    return b;
}

// The part [a, b] of a Bezier piece as a Bezier of its own (local parameter 0..1, so that steps
// along it stay far above the precision of t even where the spline is very long).
Bezier sub_bezier(const Bezier& whole, int p, double a, double b) {
    Bezier left{}, right{}, rest{};
    split_bezier(whole, p, b, left, rest);
    if (a == 0.0) return left;
    split_bezier(left, p, a / b, rest, right);
    return right;
}

// The Bezier piece as a one-span polynomial in power basis: c_e = C(p, e) sum_i (-1)^(e-i) C(e, i) b_i.
std::array<double, 12> power_of(const Bezier& b, int p) {
    static constexpr double kBinomial[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
    std::array<double, 12> c{};
    for (int e = 0; e <= p; ++e)
        for (int i = 0; i <= e; ++i) {
            const double w = kBinomial[p][e] * kBinomial[e][i] * ((e - i) % 2 == 0 ? 1.0 : -1.0);
            c[static_cast<std::size_t>(e)] += w * b[static_cast<std::size_t>(i)].x;
            c[static_cast<std::size_t>(4 + e)] += w * b[static_cast<std::size_t>(i)].y;
            c[static_cast<std::size_t>(8 + e)] += w * b[static_cast<std::size_t>(i)].r;
        }
    return c;
}

// The parts of a spline of degree p (its span polynomials) that may reach the view.
void visible_ranges(int p, const std::vector<std::array<double, 12>>& coef, const PixelRect& view,
                    std::vector<TRange>& out) {
    out.clear();
    for (std::size_t k = 0; k < coef.size(); ++k)
        visible_pieces(span_bezier(p, coef[k]), p, static_cast<int>(k), 0.0, 1.0, 0, view, out);
}

// Per-thread scratch for the visible ranges (no allocation per spline).
std::vector<TRange>& range_scratch() {
    thread_local std::vector<TRange> ranges;
    return ranges;
}

void check_spline(int degree, int n) {
    if (degree < 0 || degree > kMaxSplineDegree || n <= degree)
        fail(kExitData, "spline of degree " + std::to_string(degree) + " with " + std::to_string(n) +
                            " control points (need degree 0..3 and more points than the degree)");
}

// Degree 1 with two control points is a straight segment with a linear radius: arc length is
// proportional to t, and a linear radius has no bulge between samples, so no step cap.
void sample_segment(const SplinePoint& a, const SplinePoint& b, const Spacing& spacing, std::vector<SplinePoint>& out) {
    const double dx = b.x - a.x, dy = b.y - a.y, dr = b.r - a.r;
    const double length = std::sqrt(dx * dx + dy * dy);
    auto at = [&](double t) { return SplinePoint{a.x + t * dx, a.y + t * dy, a.r + t * dr}; };
    walk(at, [&](double pos) { return pos / length; }, length, length, a, b, spacing, out);
}

// The segment's visible parts, each sampled as a segment of its own (a sub-segment of a straight
// segment with a linear radius is one too).
void sample_segment_in(const float* cx, const float* cy, const float* cr, const Spacing& spacing,
                       const PixelRect* view, std::vector<SplinePoint>& out) {
    const SplinePoint a = control_point(cx, cy, cr, 0), b = control_point(cx, cy, cr, 1);
    if (!may_cull(cx, cy, cr, 2, view)) return sample_segment(a, b, spacing, out);
    std::vector<TRange>& ranges = range_scratch();
    ranges.clear();
    const Bezier whole{a, b};
    visible_pieces(whole, 1, 0, 0.0, 1.0, 0, *view, ranges);
    if (is_whole(ranges, 1)) return sample_segment(a, b, spacing, out);
    for (const TRange& range : ranges) {
        const Bezier part = sub_bezier(whole, 1, range.a, range.b);
        sample_segment(range.a == 0.0 ? a : part[0], range.b == 1.0 ? b : part[1], spacing, out);
    }
}

// Samples t in [ta, tb] of the curve, from `first` (at ta) to `last` (at tb): steps in t of the
// wanted length at the local speed (at most a span: each span gets a sample), then the refiner
// splits whatever came out too far apart or hides a bulge.
template <class Eval>
void walk_curve(const SpanPolys& poly, Refiner<Eval>& refiner, double ta, double tb, const SplinePoint& first,
                const SplinePoint& last) {
    refiner.out.push_back(first);
    SplinePoint prev = first;
    double t = ta;
    const double max_dt = 1.0 / (poly.n - poly.degree);
    // The step from a point is sized by the point before it (speed and radius one sample old):
    // the square root and division then overlap the next evaluation instead of waiting for it.
    // The refiner still splits every gap that comes out too long.
    const auto step_for = [&](const SplinePoint& at, double v) {
        const double step = 0.9 * refiner.spacing.at(at.r);
        return v * max_dt > step ? step / v : max_dt;
    };
    double v_prev = poly.speed(ta);
    double dt = step_for(first, v_prev);
    for (std::size_t i = 0; i + 1 < kMaxSamplesPerSpline; ++i) {
        if (!(dt > 0.0) || t + dt >= tb || t + dt == t) break;  // (no progress: the refiner bisects the rest)
        double v2;
        const SplinePoint p = poly.eval_speed2(t + dt, v2);
        const double next_dt = step_for(prev, v_prev);
        v_prev = std::sqrt(v2);
        refiner.refine(t, prev, t + dt, p, 0);
        prev = p;
        t += dt;
        dt = next_dt;
    }
    refiner.refine(t, prev, tb, last, 0);
}

// Walks the visible ranges of a curve (its span polynomials `poly`, evaluator `eval`, end points
// `first` and `last`). Runs of whole spans are walked as before, from knot to knot. A part of a
// span is walked as a polynomial of its own, from its own end points (its local parameter keeps
// steps far above the precision of t where the spline is very long). All share the spline's
// sample budget; every part's first sample counts but the spline's.
template <class Eval>
void walk_ranges(const SpanPolys& poly, const Eval& eval, const std::vector<TRange>& ranges, const SplinePoint& first,
                 const SplinePoint& last, const Spacing& spacing, std::vector<SplinePoint>& out) {
    const int degree = poly.degree, spans = poly.n - poly.degree;
    std::size_t budget = kMaxSamplesPerSpline - 1;
    thread_local SpanPolys part;
    const auto whole_span = [&](std::size_t k) { return ranges[k].a == 0.0 && ranges[k].b == 1.0; };
    for (std::size_t k = 0; k < ranges.size() && budget > 0;) {
        const TRange& range = ranges[k];
        const std::size_t limit = budget - (k > 0 ? 1 : 0);
        if (whole_span(k)) {
            std::size_t e = k;
            while (e + 1 < ranges.size() && whole_span(e + 1) && ranges[e + 1].span == ranges[e].span + 1) ++e;
            const double ta = static_cast<double>(range.span) / spans;
            const double tb = static_cast<double>(ranges[e].span + 1) / spans;
            Refiner<Eval> refiner{eval, spacing, out};
            refiner.budget = limit;
            walk_curve(poly, refiner, ta, tb, range.span == 0 ? first : eval(ta),
                       ranges[e].span + 1 == spans ? last : eval(tb));
            budget = refiner.budget;
            k = e + 1;
            continue;
        }
        const Bezier piece =
            sub_bezier(span_bezier(degree, poly.coef[static_cast<std::size_t>(range.span)]), degree, range.a, range.b);
        part.degree = degree;
        part.n = degree + 1;
        part.inv_span = 1.0;
        part.coef.assign(1, power_of(piece, degree));
        const bool starts = range.span == 0 && range.a == 0.0, ends = range.span == spans - 1 && range.b == 1.0;
        auto part_eval = [&](double u) { return part.eval(u); };
        Refiner<decltype(part_eval)> refiner{part_eval, spacing, out};
        refiner.budget = limit;
        walk_curve(part, refiner, 0.0, 1.0, starts ? first : piece[0], ends ? last : piece[static_cast<std::size_t>(degree)]);
        budget = refiner.budget;
        ++k;
    }
}

void sample_curve(int degree, const float* cx, const float* cy, const float* cr, int n, const Spacing& spacing,
                  const PixelRect* view, std::vector<SplinePoint>& out) {
    if (degree == 0) {
        const int count = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(n), kMaxSamplesPerSpline));
        for (int i = 0; i < count; ++i) out.push_back({cx[i], cy[i], cr[i]});
        return;
    }
    if (degree == 1 && n == 2) {
        sample_segment_in(cx, cy, cr, spacing, view, out);
        return;
    }
    // Per-thread scratch (no allocation per spline); contents never outlive this call.
    thread_local SpanPolys poly;
    poly.build(degree, cx, cy, cr, n);
    // End points: a clamped spline interpolates its end control points; interior from the span
    // polynomials.
    const SplinePoint first = control_point(cx, cy, cr, 0), last = control_point(cx, cy, cr, n - 1);
    auto eval = [&](double t) { return poly.eval(t); };
    const int spans = n - degree;
    if (std::equal(cx + 1, cx + n, cx) && std::equal(cy + 1, cy + n, cy)) {
        // Concentric discs (all control points at one place): 4 steps in t per span.
        const int steps = 4 * spans;
        out.push_back(first);
        for (int i = 1; i < steps; ++i) out.push_back(eval(static_cast<double>(i) / steps));
        out.push_back(last);
        return;
    }
    if (may_cull(cx, cy, cr, n, view)) {
        std::vector<TRange>& ranges = range_scratch();
        visible_ranges(degree, poly.coef, *view, ranges);
        if (!is_whole(ranges, spans)) {
            walk_ranges(poly, eval, ranges, first, last, spacing, out);
            return;
        }
    }
    Refiner<decltype(eval)> refiner{eval, spacing, out};
    walk_curve(poly, refiner, 0.0, 1.0, first, last);
}

}  // namespace

void sample_spline(int degree, const float* cx, const float* cy, const float* cr, int n,
                   double max_spacing_px, std::vector<SplinePoint>& out) {
    check_spline(degree, n);
    if (!(max_spacing_px > 0.0)) max_spacing_px = kDefaultSampleSpacing;
    sample_curve(degree, cx, cy, cr, n, Spacing{max_spacing_px, 0.0}, nullptr, out);
}

void sample_spline_discs(int degree, const float* cx, const float* cy, const float* cr, int n,
                         double max_spacing_px, std::vector<SplinePoint>& out, const PixelRect* view) {
    check_spline(degree, n);
    if (!(max_spacing_px > 0.0)) max_spacing_px = kDefaultSampleSpacing;
    sample_curve(degree, cx, cy, cr, n, Spacing{max_spacing_px, kScallopDepth}, view, out);
}

namespace {
[[noreturn]] void too_many_samples(std::uint32_t node) {
    fail(kExitData, "node " + std::to_string(node) + ": its splines are far too long for the image (over " +
                        std::to_string(kMaxSamplesPerNode) + " samples)");
}
}  // namespace

void detail::check_node(const Splines& sp, std::uint32_t node) {
    if (static_cast<std::size_t>(node) + 1 >= sp.node_spline_offset.size())
        fail(kExitData, "node " + std::to_string(node) + " has no spline offset entry");
    const std::uint32_t s0 = sp.node_spline_offset[node], s1 = sp.node_spline_offset[node + 1];
    if (s0 > s1 || (s0 < s1 && (static_cast<std::size_t>(s1) > sp.degree.size() ||
                                static_cast<std::size_t>(s1) + 1 > sp.spline_cp_offset.size())))
        fail(kExitData, "node " + std::to_string(node) + ": spline offsets out of range");
    for (std::uint32_t s = s0; s < s1; ++s) {
        const std::uint32_t c0 = sp.spline_cp_offset[s], c1 = sp.spline_cp_offset[s + 1];
        if (c0 > c1 || c1 > sp.x.size() || c1 > sp.y.size() || c1 > sp.r.size())
            fail(kExitData, "spline " + std::to_string(s) + ": control-point offsets out of range");
    }
}

namespace {

// True if no disc of the spline with control points [c0, c1) can cover a pixel of `clip`:
// x, y and r along the spline are convex combinations of the control values, so every disc
// lies in [min x - R, max x + R] x [min y - R, max y + R] with R = max r + 0.5. Non-finite
// values never prove anything.
bool spline_misses(const Splines& sp, std::uint32_t c0, std::uint32_t c1, const PixelRect& clip) {
    float xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY, rmax = -INFINITY;
    for (std::uint32_t c = c0; c < c1; ++c) {
        xmin = std::min(xmin, sp.x[c]);
        xmax = std::max(xmax, sp.x[c]);
        ymin = std::min(ymin, sp.y[c]);
        ymax = std::max(ymax, sp.y[c]);
        rmax = std::max(rmax, sp.r[c]);
    }
    const double R = static_cast<double>(rmax) + 0.5;
    if (!std::isfinite(R) || !std::isfinite(xmin) || !std::isfinite(xmax) || !std::isfinite(ymin) ||
        !std::isfinite(ymax))
        return false;
    if (R < 0.0) return true;  // every disc is skipped
    // Pixel centres of the clip span [x0, x1 - 1]; one pixel of slack on every side.
    return static_cast<double>(xmax) + R + 1.0 < clip.x0 || static_cast<double>(xmin) - R - 1.0 > clip.x1 - 1 ||
           static_cast<double>(ymax) + R + 1.0 < clip.y0 || static_cast<double>(ymin) - R - 1.0 > clip.y1 - 1;
}

}  // namespace

void sample_node(const Splines& sp, std::uint32_t node, double max_spacing_px, const PixelRect& view,
                 std::vector<SplinePoint>& out) {
    detail::check_node(sp, node);
    detail::sample_node_splines(sp, node, sp.node_spline_offset[node], sp.node_spline_offset[node + 1],
                                max_spacing_px, view, view, out);
}

void detail::sample_node_splines(const Splines& sp, std::uint32_t node, std::uint32_t first, std::uint32_t last,
                                 double max_spacing_px, const PixelRect& view, const PixelRect& clip,
                                 std::vector<SplinePoint>& out, const std::uint8_t* skip) {
    detail::check_node(sp, node);
    if (first > last || first < sp.node_spline_offset[node] || last > sp.node_spline_offset[node + 1])
        fail(kExitData, "node " + std::to_string(node) + ": spline range out of range");
    // Splines that need far more samples in the view than a real node (a few per pixel; damaged
    // or absurd control points) are refused before their samples exhaust memory. The budget
    // follows the view, not the clip, so a region or a pixel refuses exactly what the full
    // render refuses.
    const auto side = [](int lo, int hi) { return static_cast<std::size_t>(std::max<std::int64_t>(0, std::int64_t{hi} - lo)); };
    const std::size_t budget =
        kMaxSamplesPerNode + 64 * std::min<std::size_t>(side(view.x0, view.x1) * side(view.y0, view.y1), std::size_t{1} << 40);
    for (std::uint32_t s = first; s < last; ++s) {
        if (skip != nullptr && skip[s - first] != 0) continue;
        const std::uint32_t c0 = sp.spline_cp_offset[s], c1 = sp.spline_cp_offset[s + 1];
        if (spline_misses(sp, c0, c1, clip)) continue;
        const int n = static_cast<int>(c1 - c0);
        sample_spline_discs(sp.degree[s], sp.x.data() + c0, sp.y.data() + c0, sp.r.data() + c0, n,
                            max_spacing_px, out, &view);
        if (out.size() > budget) too_many_samples(node);
    }
}

PixelRect intersect(const PixelRect& a, const PixelRect& b) {
    PixelRect r{std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
    if (r.empty()) return {};
    return r;
}

PixelRect unite(const PixelRect& a, const PixelRect& b) {
    if (a.empty()) return b.empty() ? PixelRect{} : b;
    if (b.empty()) return a;
    return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

PixelRect node_bbox(const Splines& sp, std::uint32_t node, int image_w, int image_h) {
    detail::check_node(sp, node);
    const std::uint32_t s0 = sp.node_spline_offset[node], s1 = sp.node_spline_offset[node + 1];
    if (s0 == s1) return {};
    const std::uint32_t c0 = sp.spline_cp_offset[s0], c1 = sp.spline_cp_offset[s1];
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY, rmax = -INFINITY;
    bool finite = true;
    for (std::uint32_t c = c0; c < c1; ++c) {
        const double x = sp.x[c], y = sp.y[c], r = sp.r[c];
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(r)) finite = false;
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
        ymin = std::min(ymin, y);
        ymax = std::max(ymax, y);
        rmax = std::max(rmax, r);
    }
    const PixelRect image{0, 0, image_w, image_h};
    if (!finite) return image;  // non-finite samples are skipped, but stay conservative
    const double R = rmax + 0.5;
    if (R < 0.0 || c0 == c1) return {};
    auto clampi = [](double v, int lo, int hi) {
        return static_cast<int>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
    };
    PixelRect b{clampi(std::floor(xmin - R) - 1.0, 0, image_w), clampi(std::floor(ymin - R) - 1.0, 0, image_h),
                clampi(std::ceil(xmax + R) + 2.0, 0, image_w), clampi(std::ceil(ymax + R) + 2.0, 0, image_h)};
    return b.empty() ? PixelRect{} : b;
}

NodeBBoxCache build_bbox_cache(const Splines& sp, std::size_t node_count, int image_w, int image_h) {
    NodeBBoxCache cache;
    cache.box.resize(node_count);
    if (sp.node_spline_offset.size() != node_count + 1) return cache;  // no splines: all empty
    for (std::size_t n = 0; n < node_count; ++n)
        cache.box[n] = node_bbox(sp, static_cast<std::uint32_t>(n), image_w, image_h);
    return cache;
}

void update_bbox_cache(NodeBBoxCache& cache, const Splines& sp, std::uint32_t node, int image_w,
                       int image_h) {
    if (node >= cache.box.size()) cache.box.resize(static_cast<std::size_t>(node) + 1);
    cache.box[node] = node_bbox(sp, node, image_w, image_h);
}

}  // namespace spt

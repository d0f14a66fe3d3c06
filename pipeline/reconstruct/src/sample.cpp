// Dense spline sampling and conservative node bboxes.
#include <algorithm>
#include <cmath>
#include <string>

#include "spt/errors.hpp"
#include "spt/render.hpp"

namespace spt {

namespace {

double dist2_xy(const SplinePoint& a, const SplinePoint& b) {
    const double dx = a.x - b.x, dy = a.y - b.y;
    return dx * dx + dy * dy;
}

struct Sampler {
    int degree;
    const float *cx, *cy, *cr;
    int n;
    double spacing;
    std::vector<SplinePoint>& out;
    std::size_t budget;

    // Emits the samples strictly after `a` up to and including `b` (t in (ta, tb]).
    void refine(double ta, const SplinePoint& a, double tb, const SplinePoint& b, int depth) {
        if (budget == 0) return;
        if (depth < 40 && dist2_xy(a, b) > spacing * spacing) {
            const double tm = 0.5 * (ta + tb);
            const SplinePoint m = evaluate_spline(degree, cx, cy, cr, n, tm);
            refine(ta, a, tm, m, depth + 1);
            refine(tm, m, tb, b, depth + 1);
            return;
        }
        out.push_back(b);
        --budget;
    }
};

void check_spline(int degree, int n) {
    if (degree < 0 || degree > kMaxSplineDegree || n <= degree)
        fail(kExitData, "spline of degree " + std::to_string(degree) + " with " + std::to_string(n) +
                            " control points (need degree 0..3 and more points than the degree)");
}

}  // namespace

void sample_spline(int degree, const float* cx, const float* cy, const float* cr, int n,
                   double max_spacing_px, std::vector<SplinePoint>& out) {
    check_spline(degree, n);
    if (!(max_spacing_px > 0.0)) max_spacing_px = kDefaultSampleSpacing;
    if (degree == 0) {
        const int count = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(n), kMaxSamplesPerSpline));
        for (int i = 0; i < count; ++i) out.push_back({cx[i], cy[i], cr[i]});
        return;
    }
    // The curve is no longer than its control polygon: start with that many uniform steps.
    double polygon = 0.0;
    for (int i = 1; i < n; ++i) {
        const double dx = double{cx[i]} - cx[i - 1], dy = double{cy[i]} - cy[i - 1];
        polygon += std::sqrt(dx * dx + dy * dy);
    }
    double steps = std::ceil(polygon / max_spacing_px);
    if (!std::isfinite(steps) || steps < 1.0) steps = 1.0;
    steps = std::min(steps, static_cast<double>(kMaxSamplesPerSpline - 1));
    const auto m = static_cast<std::size_t>(steps);
    Sampler s{degree, cx, cy, cr, n, max_spacing_px, out, kMaxSamplesPerSpline - 1};
    SplinePoint prev = evaluate_spline(degree, cx, cy, cr, n, 0.0);
    out.push_back(prev);
    double tprev = 0.0;
    for (std::size_t i = 1; i <= m; ++i) {
        const double t = i == m ? 1.0 : static_cast<double>(i) / static_cast<double>(m);
        const SplinePoint p = evaluate_spline(degree, cx, cy, cr, n, t);
        s.refine(tprev, prev, t, p, 0);
        prev = p;
        tprev = t;
    }
}

namespace {

void check_node(const Splines& sp, std::uint32_t node) {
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

}  // namespace

void sample_node(const Splines& sp, std::uint32_t node, double max_spacing_px,
                 std::vector<SplinePoint>& out) {
    check_node(sp, node);
    for (std::uint32_t s = sp.node_spline_offset[node]; s < sp.node_spline_offset[node + 1]; ++s) {
        const std::uint32_t c0 = sp.spline_cp_offset[s];
        const int n = static_cast<int>(sp.spline_cp_offset[s + 1] - c0);
        sample_spline(sp.degree[s], sp.x.data() + c0, sp.y.data() + c0, sp.r.data() + c0, n,
                      max_spacing_px, out);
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
    check_node(sp, node);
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

// Synthetic shapes and a disc-union rebuild for the skeleton tests and the throughput tool.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "spt/skeleton.hpp"

namespace spt::test {

struct Shape {
    int w = 0, h = 0;
    int ox = 0, oy = 0;  // image coordinates of pixel (0, 0)
    std::vector<std::uint8_t> px;

    Shape(int width, int height, int origin_x = 0, int origin_y = 0)
        : w(width), h(height), ox(origin_x), oy(origin_y), px(static_cast<std::size_t>(width) * height, 0) {}
    std::uint8_t& at(int x, int y) { return px[static_cast<std::size_t>(y) * w + x]; }
    std::uint8_t at(int x, int y) const { return px[static_cast<std::size_t>(y) * w + x]; }
    ShapeView view() const { return ShapeView{px.data(), w, h, ox, oy}; }
    long count() const {
        long c = 0;
        for (auto v : px) c += v != 0;
        return c;
    }
};

inline void add_disc(Shape& s, double cx, double cy, double r, std::uint8_t v = 1) {
    for (int y = 0; y < s.h; ++y)
        for (int x = 0; x < s.w; ++x)
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) s.at(x, y) = v;
}

inline void add_rect(Shape& s, int x0, int y0, int x1, int y1, std::uint8_t v = 1) {  // inclusive
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) s.at(x, y) = v;
}

inline Shape disc_shape(double r) {
    const int n = static_cast<int>(std::ceil(2 * r)) + 3;
    Shape s(n, n, 100, 200);
    add_disc(s, n / 2, n / 2, r);
    return s;
}

inline Shape rect_shape(int rw, int rh) {
    Shape s(rw + 2, rh + 2, 10, 20);
    add_rect(s, 1, 1, rw, rh);
    return s;
}

inline Shape annulus_shape(double ro, double ri) {
    const int n = static_cast<int>(std::ceil(2 * ro)) + 3;
    Shape s(n, n);
    add_disc(s, n / 2, n / 2, ro);
    add_disc(s, n / 2, n / 2, ri, 0);
    return s;
}

inline Shape l_shape() {
    Shape s(63, 63, 5, 5);  // odd arm widths (21): see EvenWidthBarLosesAtMostOneColumn
    add_rect(s, 1, 1, 21, 61);
    add_rect(s, 1, 41, 61, 61);
    return s;
}

inline Shape star_shape(int arms, double ro, double ri) {
    const int n = static_cast<int>(std::ceil(2 * ro)) + 3;
    Shape s(n, n);
    const double c = n / 2;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const double dx = x - c, dy = y - c;
            const double a = std::atan2(dy, dx);
            // radius of the star outline at angle a: linear in angle between tips and notches
            const double sector = 2 * std::numbers::pi / arms;
            double t = std::fmod(a + 4 * std::numbers::pi, sector) / sector;  // 0..1
            t = std::fabs(2 * t - 1);                                           // 1 at tips, 0 at notch
            const double rr = ri + (ro - ri) * t;
            if (dx * dx + dy * dy <= rr * rr) s.at(x, y) = 1;
        }
    return s;
}

// Rebuilds the union of discs (x - cx)^2 + (y - cy)^2 <= (r + 0.5)^2 on the shape's crop.
inline std::vector<std::uint8_t> rebuild(const Shape& s, const BranchList& b) {
    std::vector<std::uint8_t> out(s.px.size(), 0);
    for (std::size_t i = 0; i < b.x.size(); ++i) {
        const double cx = b.x[i] - s.ox, cy = b.y[i] - s.oy, rr = b.r[i] + 0.5;
        const int x0 = std::max(0, static_cast<int>(std::floor(cx - rr)));
        const int x1 = std::min(s.w - 1, static_cast<int>(std::ceil(cx + rr)));
        const int y0 = std::max(0, static_cast<int>(std::floor(cy - rr)));
        const int y1 = std::min(s.h - 1, static_cast<int>(std::ceil(cy + rr)));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x)
                if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= rr * rr) out[static_cast<std::size_t>(y) * s.w + x] = 1;
    }
    return out;
}

struct Overlap {
    double coverage = 0;  // |shape & rebuilt| / |shape|
    double iou = 0;
};

inline Overlap overlap(const Shape& s, const BranchList& b) {
    const auto r = rebuild(s, b);
    long inter = 0, uni = 0, area = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
        const bool a = s.px[i] != 0, c = r[i] != 0;
        inter += a && c;
        uni += a || c;
        area += a;
    }
    Overlap o;
    o.coverage = area ? static_cast<double>(inter) / area : 1.0;
    o.iou = uni ? static_cast<double>(inter) / uni : 1.0;
    return o;
}

}  // namespace spt::test

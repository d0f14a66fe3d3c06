// Overlays for the linked view: highlight, spline polylines, control points.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "raster_core.hpp"
#include "spt/errors.hpp"
#include "spt/render.hpp"

namespace spt {

namespace {

inline void put(std::uint8_t* rgb, int w, int h, double x, double y, Rgb8 c) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    const double rx = std::floor(x + 0.5), ry = std::floor(y + 0.5);
    if (rx < 0 || ry < 0 || rx >= w || ry >= h) return;
    std::uint8_t* p = rgb + (static_cast<std::size_t>(ry) * static_cast<std::size_t>(w) + static_cast<std::size_t>(rx)) * 3;
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
}

inline std::uint8_t blend(std::uint8_t under, std::uint8_t over, double a) {
    return static_cast<std::uint8_t>(std::lround(under + (static_cast<double>(over) - under) * a));
}

}  // namespace

void gray_to_rgb8(const std::uint16_t* levels, int w, int h, int bit_depth, std::uint8_t* rgb) {
    const std::size_t n = static_cast<std::size_t>(std::max(w, 0)) * static_cast<std::size_t>(std::max(h, 0));
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint16_t v = levels[i];
        const std::uint8_t g = bit_depth == 16 ? static_cast<std::uint8_t>((v * 255u + 32767u) / 65535u)
                                               : static_cast<std::uint8_t>(std::min<std::uint16_t>(v, 255));
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
    }
}

void highlight_nodes(const Splines& splines, std::span<const std::uint32_t> nodes, int w, int h,
                     std::uint8_t* rgb, Rgb8 color, double opacity, double max_spacing_px) {
    if (w <= 0 || h <= 0) return;
    const double a = std::clamp(opacity, 0.0, 1.0);
    // Union of the selected shapes first, so overlapping selections blend once.
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
    std::vector<SplinePoint> samples;
    std::vector<double> diff;
    for (std::uint32_t n : nodes) {
        if (n == 0) {  // the root's shape is the whole image (as for reconstruct --mask 0)
            std::fill(mask.begin(), mask.end(), std::uint8_t{1});
            continue;
        }
        samples.clear();
        sample_node(splines, n, max_spacing_px, PixelRect{0, 0, w, h}, samples);
        detail::raster_runs(samples, PixelRect{0, 0, w, h}, diff, [&](int y, int xb, int xe) {
            std::memset(mask.data() + static_cast<std::size_t>(y) * w + xb, 1, static_cast<std::size_t>(xe - xb));
        });
    }
    for (std::size_t p = 0; p < mask.size(); ++p) {
        if (mask[p] == 0) continue;
        std::uint8_t* q = rgb + 3 * p;
        q[0] = blend(q[0], color.r, a);
        q[1] = blend(q[1], color.g, a);
        q[2] = blend(q[2], color.b, a);
    }
}

Rgb8 degree_color(int degree) {
    switch (degree) {
        case 0: return {160, 160, 160};
        case 1: return {40, 90, 255};
        case 2: return {40, 200, 60};
        default: return {255, 150, 20};
    }
}

void overlay_splines(const Splines& splines, std::span<const std::uint32_t> nodes, int w, int h,
                     std::uint8_t* rgb, const Rgb8* color) {
    if (w <= 0 || h <= 0) return;
    std::vector<SplinePoint> samples;
    for (std::uint32_t n : nodes) {
        (void)node_bbox(splines, n, w, h);  // validates the offsets
        for (std::uint32_t s = splines.node_spline_offset[n]; s < splines.node_spline_offset[n + 1]; ++s) {
            const std::uint32_t c0 = splines.spline_cp_offset[s];
            const Rgb8 c = color != nullptr ? *color : degree_color(splines.degree[s]);
            samples.clear();
            sample_spline(splines.degree[s], splines.x.data() + c0, splines.y.data() + c0, splines.r.data() + c0,
                          static_cast<int>(splines.spline_cp_offset[s + 1] - c0), kDefaultSampleSpacing, samples);
            for (const SplinePoint& p : samples) put(rgb, w, h, p.x, p.y, c);
        }
    }
}

void overlay_control_points(const Splines& splines, std::span<const std::uint32_t> nodes, int w,
                            int h, std::uint8_t* rgb, int half_size) {
    if (w <= 0 || h <= 0) return;
    half_size = std::clamp(half_size, 0, 64);
    for (std::uint32_t n : nodes) {
        if (static_cast<std::size_t>(n) + 1 >= splines.node_spline_offset.size())
            fail(kExitData, "overlay: node without spline offsets");
        for (std::uint32_t s = splines.node_spline_offset[n]; s < splines.node_spline_offset[n + 1]; ++s) {
            if (s >= splines.degree.size() || static_cast<std::size_t>(s) + 1 >= splines.spline_cp_offset.size())
                fail(kExitData, "overlay: spline offsets out of range");
            const Rgb8 c = degree_color(splines.degree[s]);
            const std::uint32_t c1 = std::min<std::uint32_t>(splines.spline_cp_offset[s + 1],
                                                             static_cast<std::uint32_t>(splines.x.size()));
            for (std::uint32_t i = splines.spline_cp_offset[s]; i < c1 && i < splines.y.size(); ++i)
                for (int dy = -half_size; dy <= half_size; ++dy)
                    for (int dx = -half_size; dx <= half_size; ++dx)
                        put(rgb, w, h, double{splines.x[i]} + dx, double{splines.y[i]} + dy, c);
        }
    }
}

}  // namespace spt

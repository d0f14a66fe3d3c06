#include "spt/augment.hpp"

#include <cmath>
#include <cstring>
#include <numbers>
#include <string>

#include "spt/errors.hpp"

namespace spt {

namespace {

// Stream tags: one per transformation component, so draws are independent.
enum : std::uint64_t { kDispX = 1, kDispY = 2, kRadius = 3, kRotation = 4, kScale = 5 };

std::uint64_t float_bits(float v) {
    if (v == 0.0f) v = 0.0f;  // -0 and +0 are the same position
    std::uint32_t b = 0;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

void check_range(const PerturbRange& r, const char* name) {
    if (!std::isfinite(r.min) || !std::isfinite(r.max) || r.min > r.max)
        fail(kExitUsage, std::string(name) + " range " + std::to_string(r.min) + ".." + std::to_string(r.max) +
                             " is not a finite min <= max");
}

}  // namespace

void validate(const PerturbParams& p) {
    check_range(p.displacement, "displacement");
    check_range(p.radius_scale, "radius scale");
    check_range(p.rotation, "rotation");
    check_range(p.scale, "scale");
    if (!std::isfinite(p.sigma_factor) || p.sigma_factor < 0)
        fail(kExitUsage, "sigma factor " + std::to_string(p.sigma_factor) + " is not a finite number >= 0");
    // Below a hundredth of a pixel the field's cells would be too small to index (the grid
    // clamps, and the field turns rigid); such lengths mean nothing for pixel images anyway.
    if (!std::isfinite(p.coherence_px) || (p.coherence_px != 0 && !(p.coherence_px >= kMinCoherencePx)))
        fail(kExitUsage, "coherence " + std::to_string(p.coherence_px) + " is neither 0 nor a length >= 0.01 px");
}

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

std::uint64_t mix_key(std::uint64_t a, std::uint64_t b) { return splitmix64(a ^ splitmix64(b + 0x632be59bd9b4e019ull)); }

double uniform_open01(std::uint64_t key) {
    // 53 random bits, shifted by half a step: never 0, never 1.
    return (double(splitmix64(key) >> 11) + 0.5) * 0x1.0p-53;
}

double standard_normal(std::uint64_t key) {
    const double u1 = uniform_open01(mix_key(key, 1));
    const double u2 = uniform_open01(mix_key(key, 2));
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

double draw_from(const PerturbRange& range, const PerturbParams& params, double z) {
    double v = range.mean() + params.sigma_factor * range.span() * z;
    if (params.clamp) v = std::fmin(range.max, std::fmax(range.min, v));
    return v;
}

double draw(const PerturbRange& range, const PerturbParams& params, std::uint64_t key) {
    return draw_from(range, params, standard_normal(key));
}

namespace {

std::int64_t grid_index(double g) {
    return static_cast<std::int64_t>(std::fmax(-4.0e18, std::fmin(4.0e18, std::floor(g))));  // NaN -> 4e18 (fmin drops the NaN)
}

double corner_normal(std::uint64_t key, std::int64_t cx, std::int64_t cy) {
    return standard_normal(mix_key(mix_key(key, static_cast<std::uint64_t>(cx)), static_cast<std::uint64_t>(cy)));
}

// Smoothstep-weighted, variance-normalized interpolation of the four corner values.
template <class Corner>
double field_at(double x, double y, double cell, Corner&& corner) {
    const double gx = x / cell, gy = y / cell;
    const std::int64_t ix = grid_index(gx), iy = grid_index(gy);
    double fx = std::fmin(1.0, std::fmax(0.0, gx - double(ix)));
    double fy = std::fmin(1.0, std::fmax(0.0, gy - double(iy)));
    fx = fx * fx * (3.0 - 2.0 * fx);
    fy = fy * fy * (3.0 - 2.0 * fy);
    const double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
    const double sum = w00 * corner(ix, iy) + w10 * corner(ix + 1, iy) + w01 * corner(ix, iy + 1) +
                       w11 * corner(ix + 1, iy + 1);
    return sum / std::sqrt(w00 * w00 + w10 * w10 + w01 * w01 + w11 * w11);
}

// The corner values of one field over a rectangle of grid cells, computed once (the same
// numbers as corner_normal, so the result does not depend on the cache).
struct FieldCache {
    std::int64_t ix0 = 0, iy0 = 0, nx = 0, ny = 0;
    std::vector<double> values;
    std::uint64_t key = 0;
    double at(std::int64_t cx, std::int64_t cy) const {
        const std::int64_t i = cx - ix0, j = cy - iy0;
        if (i < 0 || j < 0 || i >= nx || j >= ny) return corner_normal(key, cx, cy);
        return values[std::size_t(j * nx + i)];
    }
};

}  // namespace

double normal_field(std::uint64_t key, double x, double y, double cell) {
    return field_at(x, y, cell, [&](std::int64_t cx, std::int64_t cy) { return corner_normal(key, cx, cy); });
}

std::uint64_t fnv1a64(const void* data, std::size_t size) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 0x100000001b3ull;
    return h;
}

std::uint64_t variant_seed(std::uint64_t seed, std::uint64_t name_hash, std::uint64_t index) {
    return mix_key(mix_key(seed, name_hash), index);
}

void perturb_splines(Splines& s, std::size_t node_count, std::span<const std::uint8_t> selected,
                     const PerturbParams& params, std::uint64_t seed, int image_w, int image_h) {
    validate(params);
    const std::size_t splines = s.degree.size();
    const std::size_t cps = s.x.size();
    if (s.node_spline_offset.size() != node_count + 1 || s.spline_cp_offset.size() != splines + 1 ||
        s.y.size() != cps || s.r.size() != cps || s.node_spline_offset.back() != splines ||
        s.spline_cp_offset.back() != cps)
        fail(kExitData, "spline offsets do not match the node, spline and control-point counts");
    if (!selected.empty() && selected.size() != node_count)
        fail(kExitUsage, "node selection has " + std::to_string(selected.size()) + " entries for " +
                             std::to_string(node_count) + " nodes");
    for (std::size_t n = 0; n < node_count; ++n)
        if (s.node_spline_offset[n] > s.node_spline_offset[n + 1]) fail(kExitData, "spline offsets are not monotone");
    for (std::size_t k = 0; k < splines; ++k)
        if (s.spline_cp_offset[k] > s.spline_cp_offset[k + 1]) fail(kExitData, "control-point offsets are not monotone");

    auto is_selected = [&](std::size_t n) { return selected.empty() ? n != 0 : selected[n] != 0; };
    auto node_cp_range = [&](std::size_t n) {
        return std::pair<std::size_t, std::size_t>{s.spline_cp_offset[s.node_spline_offset[n]],
                                                   s.spline_cp_offset[s.node_spline_offset[n + 1]]};
    };

    double cx = 0.5 * (image_w - 1), cy = 0.5 * (image_h - 1);  // pixel centres at integers
    if (params.centre == PerturbCentre::Selection) {
        double sx = 0, sy = 0;
        std::size_t count = 0;
        for (std::size_t n = 0; n < node_count; ++n) {
            if (!is_selected(n)) continue;
            const auto [b, e] = node_cp_range(n);
            for (std::size_t i = b; i < e; ++i) sx += s.x[i], sy += s.y[i], ++count;
        }
        if (count > 0) cx = sx / double(count), cy = sy / double(count);
    }

    // Coherent mode: the corner values of the five fields over the selected control points.
    const bool coherent = params.coherence_px > 0;
    const std::uint64_t base_key = mix_key(seed, 0);  // (the 0 keeps earlier versions' draws)
    const std::uint64_t field_key = mix_key(base_key, 0xf1e1dull);
    FieldCache fields[6];
    if (coherent) {
        double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
        for (std::size_t n = 0; n < node_count; ++n) {
            if (!is_selected(n)) continue;
            const auto [b, e] = node_cp_range(n);
            for (std::size_t i = b; i < e; ++i) {
                if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
                x0 = std::fmin(x0, s.x[i]), x1 = std::fmax(x1, s.x[i]);
                y0 = std::fmin(y0, s.y[i]), y1 = std::fmax(y1, s.y[i]);
            }
        }
        const double cell = params.coherence_px;
        for (std::uint64_t tag = kDispX; tag <= kScale; ++tag) {
            FieldCache& f = fields[tag];
            f.key = mix_key(field_key, tag);
            if (!(x0 <= x1 && y0 <= y1)) continue;
            const std::int64_t ix0 = grid_index(x0 / cell), ix1 = grid_index(x1 / cell) + 1;
            const std::int64_t iy0 = grid_index(y0 / cell), iy1 = grid_index(y1 / cell) + 1;
            if (ix1 - ix0 > 4096 || iy1 - iy0 > 4096 || (ix1 - ix0 + 1) * (iy1 - iy0 + 1) > (1 << 20)) continue;
            f.ix0 = ix0, f.iy0 = iy0, f.nx = ix1 - ix0 + 1, f.ny = iy1 - iy0 + 1;
            f.values.resize(std::size_t(f.nx * f.ny));
            for (std::int64_t j = 0; j < f.ny; ++j)
                for (std::int64_t i = 0; i < f.nx; ++i)
                    f.values[std::size_t(j * f.nx + i)] = corner_normal(f.key, ix0 + i, iy0 + j);
        }
    }

    const double deg = std::numbers::pi / 180.0;
    for (std::size_t n = 0; n < node_count; ++n) {
        if (!is_selected(n)) continue;
        const auto [b, e] = node_cp_range(n);
        if (b == e) continue;
        double ncx = cx, ncy = cy;
        if (params.centre == PerturbCentre::Node) {
            double sx = 0, sy = 0;
            for (std::size_t i = b; i < e; ++i) sx += s.x[i], sy += s.y[i];
            ncx = sx / double(e - b);
            ncy = sy / double(e - b);
        }
        for (std::size_t i = b; i < e; ++i) {
            // Keyed by the point alone, not its node: one object has other node ids in other
            // channels (and often in its parent), and coincident points must move alike.
            const std::uint64_t key = mix_key(base_key, (float_bits(s.x[i]) << 32) | float_bits(s.y[i]));
            const double x0 = s.x[i], y0 = s.y[i];
            auto z = [&](std::uint64_t tag) {
                if (!coherent) return standard_normal(mix_key(key, tag));
                const FieldCache& f = fields[tag];
                return field_at(x0, y0, params.coherence_px,
                                [&](std::int64_t cx, std::int64_t cy) { return f.at(cx, cy); });
            };
            double x = x0 + draw_from(params.displacement, params, z(kDispX));
            double y = y0 + draw_from(params.displacement, params, z(kDispY));
            const double r = std::fmax(0.0, double(s.r[i]) * draw_from(params.radius_scale, params, z(kRadius)));
            const double theta = draw_from(params.rotation, params, z(kRotation)) * deg;
            const double c = std::cos(theta), sn = std::sin(theta);
            const double dx = x - ncx, dy = y - ncy;
            x = ncx + c * dx - sn * dy;
            y = ncy + sn * dx + c * dy;
            const double k = draw_from(params.scale, params, z(kScale));
            x = ncx + k * (x - ncx);
            y = ncy + k * (y - ncy);
            s.x[i] = float(x);
            s.y[i] = float(y);
            s.r[i] = float(r);
        }
    }
}

void perturb_document(Document& doc, const PerturbParams& params, std::uint64_t seed,
                      std::span<const std::uint32_t> nodes, const std::string& only_channel) {
    validate(params);
    bool found = only_channel.empty();
    for (std::size_t c = 0; c < doc.channels.size(); ++c) {
        Channel& ch = doc.channels[c];
        if (!only_channel.empty() && ch.name != only_channel) continue;
        found = true;
        if (!ch.has_splines) fail(kExitData, "channel " + ch.name + " has no splines");
        const std::size_t n = ch.tree.size();
        std::vector<std::uint8_t> selected;
        if (!nodes.empty()) {
            selected.assign(n, 0);
            for (const std::uint32_t id : nodes) {
                if (id >= n)
                    fail(kExitUsage, "node " + std::to_string(id) + " is not within 0.." + std::to_string(n - 1) +
                                         " in channel " + ch.name);
                selected[id] = 1;
            }
        }
        perturb_splines(ch.splines, n, selected, params, seed, int(doc.width), int(doc.height));
    }
    if (!found) fail(kExitUsage, "no channel '" + only_channel + "'");
}

}  // namespace spt

// Icicle scene: attributes, colours, panel geometry; the bitmap text used by the PNG output.
#include <algorithm>
#include <cmath>

#include "colormap_data.hpp"
#include "font_data.hpp"
#include "spt/errors.hpp"
#include "spt/icicle.hpp"

namespace spt {

ColorBy parse_color_by(const std::string& name) {
    if (name == "area") return ColorBy::Area;
    if (name == "perimeter") return ColorBy::Perimeter;
    if (name == "circularity") return ColorBy::Circularity;
    if (name == "complexity") return ColorBy::Complexity;
    if (name == "level") return ColorBy::Level;
    if (name == "skeleton-points") return ColorBy::SkeletonPoints;
    if (name == "control-points") return ColorBy::ControlPoints;
    fail(kExitUsage, "--color-by '" + name + "': expected area, perimeter, circularity, complexity, level, "
                     "skeleton-points or control-points");
}

std::string color_by_name(ColorBy by) {
    switch (by) {
        case ColorBy::Area: return "area";
        case ColorBy::Perimeter: return "perimeter";
        case ColorBy::Circularity: return "circularity";
        case ColorBy::Complexity: return "complexity";
        case ColorBy::Level: return "level";
        case ColorBy::SkeletonPoints: return "skeleton-points";
        case ColorBy::ControlPoints: return "control-points";
    }
    return "?";
}

bool color_by_log(ColorBy by) {
    return by == ColorBy::Area || by == ColorBy::Perimeter || by == ColorBy::SkeletonPoints ||
           by == ColorBy::ControlPoints;
}

std::vector<std::uint64_t> skeleton_point_counts(const Channel& c) {
    const std::size_t n = c.tree.size();
    const Skeletons& s = c.skeletons;
    if (!c.has_skeletons || s.node_branch_offset.size() != n + 1) return {};
    std::vector<std::uint64_t> out(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t b0 = s.node_branch_offset[i], b1 = s.node_branch_offset[i + 1];
        if (b0 > b1 || b1 >= s.branch_point_offset.size()) fail(kExitData, "channel " + c.name + ": malformed skeleton offsets");
        const std::uint32_t p0 = s.branch_point_offset[b0], p1 = s.branch_point_offset[b1];
        out[i] = p1 >= p0 ? p1 - p0 : 0;
    }
    return out;
}

std::vector<std::uint64_t> control_point_counts(const Channel& c) {
    const std::size_t n = c.tree.size();
    const Splines& s = c.splines;
    if (!c.has_splines || s.node_spline_offset.size() != n + 1) return {};
    std::vector<std::uint64_t> out(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t b0 = s.node_spline_offset[i], b1 = s.node_spline_offset[i + 1];
        if (b0 > b1 || b1 >= s.spline_cp_offset.size()) fail(kExitData, "channel " + c.name + ": malformed spline offsets");
        const std::uint32_t p0 = s.spline_cp_offset[b0], p1 = s.spline_cp_offset[b1];
        out[i] = p1 >= p0 ? p1 - p0 : 0;
    }
    return out;
}

std::vector<double> node_attribute(const Channel& c, ColorBy by) {
    const NodeArrays& t = c.tree;
    const std::size_t n = t.size();
    std::vector<double> v(n, 0.0);
    auto need = [&](bool ok, const char* what) {
        if (!ok) fail(kExitData, std::string("channel ") + c.name + " has no " + what + " (needed by --color-by " + color_by_name(by) + ")");
    };
    switch (by) {
        case ColorBy::Area:
            for (std::size_t i = 0; i < n; ++i) v[i] = double(t.area[i]);
            break;
        case ColorBy::Perimeter:
        case ColorBy::Circularity:
        case ColorBy::Complexity:
            need(t.perimeter.size() == n, "perimeters");
            for (std::size_t i = 0; i < n; ++i) {
                const double p = double(t.perimeter[i]), a = double(t.area[i]);
                if (by == ColorBy::Perimeter) v[i] = p;
                else if (by == ColorBy::Circularity) v[i] = p > 0 ? 4.0 * 3.14159265358979323846 * a / (p * p) : 0.0;
                else v[i] = a > 0 ? p / a : 0.0;
            }
            break;
        case ColorBy::Level:
            for (std::size_t i = 0; i < n; ++i) v[i] = double(t.level[i]);
            break;
        case ColorBy::SkeletonPoints: {
            const auto counts = skeleton_point_counts(c);
            need(!counts.empty(), "skeletons (packed containers drop them: use the fit-splines or skeletonize output)");
            for (std::size_t i = 0; i < n; ++i) v[i] = double(counts[i]);
            break;
        }
        case ColorBy::ControlPoints: {
            const auto counts = control_point_counts(c);
            need(!counts.empty(), "splines");
            for (std::size_t i = 0; i < n; ++i) v[i] = double(counts[i]);
            break;
        }
    }
    return v;
}

Rgb icicle_colormap(double t) {
    if (!(t >= 0.0)) t = 0.0;
    if (t > 1.0) t = 1.0;
    const int k = static_cast<int>(std::floor(t * 255.0 + 0.5));
    const auto& e = icicle_cmap::kRgb[k];
    return Rgb{e[0], e[1], e[2]};
}

double cushion_profile(double t) {
    // Cubic Bezier with control values 0.9, 0.9, 0.9, 0.45.
    const double s = 1.0 - t;
    return 0.9 * s * s * s + 0.9 * 3.0 * s * s * t + 0.9 * 3.0 * s * t * t + 0.45 * t * t * t;
}

namespace {
double mapped(ColorBy by, double v) { return color_by_log(by) ? std::log10(1.0 + std::max(v, 0.0)) : v; }
}  // namespace

IcicleScene build_icicle_scene(const Channel& channel, const IcicleOptions& o) {
    if (o.width < 160 || o.height < 100 || o.width > 16384 || o.height > 16384)
        fail(kExitUsage, "--width/--height: the panel must be between 160x100 and 16384x16384 pixels");
    IcicleScene s;
    s.width = o.width;
    s.height = o.height;
    s.bit_depth = o.bit_depth;
    s.color_by = o.color_by;
    s.plot_x = 64;
    s.plot_y = 8;
    s.plot_w = o.width - s.plot_x - 8;
    s.plot_h = o.height - s.plot_y - 40;
    s.legend_x = s.plot_x;
    s.legend_y = s.plot_y + s.plot_h + 10;
    s.legend_w = std::min(256, s.plot_w / 2);
    s.legend_h = 10;
    const double band = std::clamp(std::floor(s.plot_h / 40.0 + 0.5), 4.0, 16.0);
    s.layout = layout_icicle(channel.tree, channel.kind, o.zoom, s.plot_w, s.plot_h, band, o.min_item_px);
    s.items = icicle_items(s.layout, channel.tree, o.min_item_px);
    s.attribute = node_attribute(channel, o.color_by);
    const std::size_t n = channel.tree.size();
    bool first = true;
    for (std::size_t i = 0; i < n; ++i) {
        if (!s.layout.in_plot[i]) continue;
        const double m = mapped(o.color_by, s.attribute[i]);
        if (!std::isfinite(m)) continue;
        if (first || m < s.attr_lo) s.attr_lo = m;
        if (first || m > s.attr_hi) s.attr_hi = m;
        first = false;
    }
    const bool has_removed = channel.removed.size() == n;
    for (std::size_t k = 0; k < s.items.size(); ++k) {
        const std::uint32_t node = s.items.node[k];
        const double m = mapped(o.color_by, s.attribute[node]);
        const double t = s.attr_hi > s.attr_lo ? (m - s.attr_lo) / (s.attr_hi - s.attr_lo) : 0.5;
        Rgb c = icicle_colormap(t);
        if (s.items.merged[k]) {  // half the saturation: a merged run reads as an aggregate
            const int mx = std::max({c.r, c.g, c.b});
            auto half = [&](std::uint8_t v) { return std::uint8_t((v + mx + 1) / 2); };
            c = Rgb{half(c.r), half(c.g), half(c.b)};
        }
        s.item_color.push_back(c);
        bool removed = has_removed;
        if (has_removed)
            for (std::uint32_t j = s.items.member_offset[k]; j < s.items.member_offset[k + 1]; ++j)
                removed = removed && channel.removed[s.items.members[j]] != 0;
        s.item_removed.push_back(removed ? 1 : 0);
    }
    for (std::uint32_t v : o.selected) {
        if (v >= n) fail(kExitUsage, "--select: node " + std::to_string(v) + " is not in the tree");
        if (s.layout.in_plot[v]) s.selected.push_back(v);
    }
    std::sort(s.selected.begin(), s.selected.end());
    s.selected.erase(std::unique(s.selected.begin(), s.selected.end()), s.selected.end());
    return s;
}

void draw_text(std::uint8_t* rgb, int w, int h, int x, int y_top, const std::string& text, Rgb color) {
    using namespace icicle_font;
    for (std::size_t i = 0; i < text.size(); ++i) {
        int ch = static_cast<unsigned char>(text[i]);
        if (ch < 32 || ch > 126) ch = '?';
        const std::uint8_t* glyph = kCoverage[ch - 32];
        const int gx = x + int(i) * kCellW;
        for (int yy = 0; yy < kCellH; ++yy) {
            const int py = y_top + yy;
            if (py < 0 || py >= h) continue;
            for (int xx = 0; xx < kCellW; ++xx) {
                const int px = gx + xx;
                if (px < 0 || px >= w) continue;
                const int a = glyph[yy * kCellW + xx];
                if (a == 0) continue;
                std::uint8_t* d = rgb + (std::size_t(py) * std::size_t(w) + std::size_t(px)) * 3;
                d[0] = std::uint8_t((d[0] * (255 - a) + color.r * a + 127) / 255);
                d[1] = std::uint8_t((d[1] * (255 - a) + color.g * a + 127) / 255);
                d[2] = std::uint8_t((d[2] * (255 - a) + color.b * a + 127) / 255);
            }
        }
    }
}

int text_width(const std::string& text) { return int(text.size()) * icicle_font::kCellW; }

std::string base64_encode(std::span<const std::uint8_t> bytes) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const std::uint32_t v = (std::uint32_t(bytes[i]) << 16) | (std::uint32_t(bytes[i + 1]) << 8) | bytes[i + 2];
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += table[(v >> 6) & 63];
        out += table[v & 63];
    }
    if (i + 1 == bytes.size()) {
        const std::uint32_t v = std::uint32_t(bytes[i]) << 16;
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += "==";
    } else if (i + 2 == bytes.size()) {
        const std::uint32_t v = (std::uint32_t(bytes[i]) << 16) | (std::uint32_t(bytes[i + 1]) << 8);
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += table[(v >> 6) & 63];
        out += '=';
    }
    return out;
}

}  // namespace spt

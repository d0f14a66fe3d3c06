// Icicle scene -> RGB8 panel and SVG (same geometry, same colours).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "font_data.hpp"
#include "spt/icicle.hpp"

namespace spt {

namespace {

constexpr double kRemovedAlpha = 0.35;  // opacity of removed nodes over the white background
constexpr Rgb kInk{48, 48, 48};
constexpr Rgb kSelect{255, 0, 0};

std::string fmt(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

std::string hex(Rgb c) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
    return buf;
}

// A base colour at full value (HSV V = 1): what the cushion's shading multiplies, in the PNG
// and the SVG alike.
struct UnitRgb {
    double r, g, b;
};
UnitRgb at_full_value(Rgb c) {
    const double mx = std::max({1, int(c.r), int(c.g), int(c.b)});
    return {c.r / mx, c.g / mx, c.b / mx};
}
Rgb to_rgb(UnitRgb c) {
    return {std::uint8_t(255.0 * c.r + 0.5), std::uint8_t(255.0 * c.g + 0.5), std::uint8_t(255.0 * c.b + 0.5)};
}

std::string xml_escape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\n': out += "&#10;"; break;
            default: out += c;
        }
    }
    return out;
}

int depth_range(const IcicleLayout& L) {
    return std::abs(int(L.level_extreme) - int(L.level_top));
}

// Level shown at plot row centre y (for the gray bar).
std::uint16_t level_at(const IcicleLayout& L, double y) {
    const int range = depth_range(L);
    if (range == 0 || y < L.root_band) return L.level_top;
    const double f = std::clamp((y - L.root_band) / (L.height - L.root_band), 0.0, 1.0);
    const int d = int(std::floor(f * range + 0.5));
    return std::uint16_t(L.kind == TreeKind::Max ? int(L.level_top) + d : int(L.level_top) - d);
}

std::uint8_t gray8(int bit_depth, std::uint16_t level) {
    return std::uint8_t(bit_depth == 16 ? level >> 8 : std::min<int>(level, 255));
}

struct Tick {
    int y;  // panel coordinates
    std::uint16_t level;
};

// Labelled ticks: the top and extreme levels, then multiples of a 1-2-5 step between them that
// are at least one text line away from the ticks already placed.
std::vector<Tick> axis_ticks(const IcicleScene& s) {
    const IcicleLayout& L = s.layout;
    std::vector<Tick> ticks;
    auto y_of = [&](std::uint16_t level) { return s.plot_y + icicle_px(L.y_of_level(level)); };
    ticks.push_back({y_of(L.level_top), L.level_top});
    const int range = depth_range(L);
    if (range == 0) return ticks;
    ticks.push_back({y_of(L.level_extreme), L.level_extreme});
    const int max_ticks = std::max(1, std::min(10, s.plot_h / 40));
    long step = 1;
    for (long mag = 1;; mag *= 10) {
        bool found = false;
        for (long m : {1L, 2L, 5L})
            if (range / (m * mag) <= max_ticks) {
                step = m * mag;
                found = true;
                break;
            }
        if (found) break;
    }
    const int lo = std::min<int>(L.level_top, L.level_extreme), hi = std::max<int>(L.level_top, L.level_extreme);
    for (long v = (lo / step + 1) * step; v < hi; v += step) {
        const int y = y_of(std::uint16_t(v));
        bool clear = true;
        for (const Tick& t : ticks) clear = clear && std::abs(t.y - y) >= icicle_font::kCellH;
        if (clear) ticks.push_back({y, std::uint16_t(v)});
    }
    std::sort(ticks.begin(), ticks.end(), [](const Tick& a, const Tick& b) { return a.y < b.y; });
    return ticks;
}

std::string legend_name(const IcicleScene& s) {
    return color_by_name(s.color_by) + (color_by_log(s.color_by) ? " (log scale)" : "");
}
double unmapped(const IcicleScene& s, double m) { return color_by_log(s.color_by) ? std::pow(10.0, m) - 1.0 : m; }
std::string legend_lo(const IcicleScene& s) { return fmt(unmapped(s, s.attr_lo)); }
std::string legend_hi(const IcicleScene& s) { return fmt(unmapped(s, s.attr_hi)); }
std::string caption(const IcicleScene& s, const Channel& c) {
    std::string text = c.name + " " + (c.kind == TreeKind::Max ? "max-tree" : "min-tree") + ", " +
                       std::to_string(c.tree.size()) + " nodes";
    if (s.layout.top != 0) text += ", subtree of node " + std::to_string(s.layout.top);
    return text;
}

// Selection outline rectangle of a node, plot coordinates: its pixel rectangle, grown around
// its centre to at least kMinOutline px each way (so a tiny node's selection stays visible),
// kept inside the plot.
constexpr int kMinOutline = 8;
void grow(int& a0, int& a1, int limit) {
    if (a1 - a0 < kMinOutline) {
        const int c = (a0 + a1) / 2;
        a0 = c - kMinOutline / 2;
        a1 = a0 + kMinOutline;
    }
    if (a0 < 0) a1 -= a0, a0 = 0;
    if (a1 > limit) a0 -= a1 - limit, a1 = limit;
    a0 = std::max(a0, 0);
}
void node_pixel_rect(const IcicleLayout& L, std::uint32_t v, int& x0, int& x1, int& y0, int& y1) {
    x0 = icicle_px(L.x0[v]);
    x1 = icicle_px(L.x1[v]);
    y0 = icicle_px(L.y0[v]);
    y1 = icicle_px(L.y1[v]);
    grow(x0, x1, int(L.width));
    grow(y0, y1, int(L.height));
}

std::string node_title(const IcicleScene& s, const Channel& c, std::uint32_t v, const std::vector<std::uint64_t>& skel,
                       const std::vector<std::uint64_t>& cps) {
    const NodeArrays& t = c.tree;
    std::string text = "node " + std::to_string(v);
    if (v != 0) text += "\nparent " + std::to_string(t.parent[v]);
    text += "\nlevel " + std::to_string(t.level[v]);
    if (v != s.layout.top) text += " (from " + std::to_string(t.level[t.parent[v]]) + ")";
    text += "\narea " + std::to_string(t.area[v]);
    if (t.perimeter.size() == t.size()) {
        const double p = double(t.perimeter[v]), a = double(t.area[v]);
        text += "\nperimeter " + std::to_string(t.perimeter[v]);
        text += "\ncircularity " + fmt(p > 0 ? 4.0 * 3.14159265358979323846 * a / (p * p) : 0.0);
        text += "\ncomplexity " + fmt(a > 0 ? p / a : 0.0);
    }
    if (t.depth.size() == t.size()) text += "\ndepth " + std::to_string(t.depth[v]);
    if (!skel.empty()) text += "\nskeleton points " + std::to_string(skel[v]);
    if (!cps.empty()) text += "\ncontrol points " + std::to_string(cps[v]);
    if (c.removed.size() == t.size() && c.removed[v]) text += "\nremoved";
    return text;
}

}  // namespace

std::vector<std::uint8_t> rasterize_icicle(const IcicleScene& s, const Channel& c) {
    const int W = s.width, H = s.height;
    std::vector<std::uint8_t> rgb(std::size_t(W) * std::size_t(H) * 3, 255);
    auto put = [&](int x, int y, Rgb col) {
        if (x < 0 || y < 0 || x >= W || y >= H) return;
        std::uint8_t* d = &rgb[(std::size_t(y) * std::size_t(W) + std::size_t(x)) * 3];
        d[0] = col.r;
        d[1] = col.g;
        d[2] = col.b;
    };
    const IcicleItems& it = s.items;
    std::vector<double> bu, bv;
    for (std::size_t k = 0; k < it.size(); ++k) {
        const int w = it.x1[k] - it.x0[k], h = it.y1[k] - it.y0[k];
        bu.resize(std::size_t(w));
        bv.resize(std::size_t(h));
        for (int i = 0; i < w; ++i) bu[std::size_t(i)] = cushion_profile((i + 0.5) / w);
        for (int j = 0; j < h; ++j) bv[std::size_t(j)] = cushion_profile((j + 0.5) / h);
        // HSV with V replaced by the cushion: the colour at V = 1 times the profile.
        const auto [r1, g1, b1] = at_full_value(s.item_color[k]);
        const bool removed = s.item_removed[k] != 0;
        // Clipped to the plot and the picture: a malformed tree (children larger than their
        // parent) lays items out past the panel.
        const int i0 = std::max(0, std::max(-it.x0[k], -(s.plot_x + it.x0[k])));
        const int i1 = std::min(w, std::min(s.plot_w - it.x0[k], W - (s.plot_x + it.x0[k])));
        const int j0 = std::max(0, std::max(-it.y0[k], -(s.plot_y + it.y0[k])));
        const int j1 = std::min(h, std::min(s.plot_h - it.y0[k], H - (s.plot_y + it.y0[k])));
        for (int j = j0; j < j1 && i0 < i1; ++j) {
            const int y = s.plot_y + it.y0[k] + j;
            std::uint8_t* px = &rgb[(std::size_t(y) * std::size_t(W) + std::size_t(s.plot_x + it.x0[k] + i0)) * 3];
            for (int i = i0; i < i1; ++i, px += 3) {
                const double v = 255.0 * bu[std::size_t(i)] * bv[std::size_t(j)];
                double r = r1 * v, g = g1 * v, b = b1 * v;
                if (removed) {
                    r = 255.0 * (1.0 - kRemovedAlpha) + kRemovedAlpha * r;
                    g = 255.0 * (1.0 - kRemovedAlpha) + kRemovedAlpha * g;
                    b = 255.0 * (1.0 - kRemovedAlpha) + kRemovedAlpha * b;
                }
                px[0] = std::uint8_t(r + 0.5);
                px[1] = std::uint8_t(g + 0.5);
                px[2] = std::uint8_t(b + 0.5);
            }
        }
    }
    // Selection outlines (2 px inside the node's rectangle, grown to at least 8 x 8 px).
    for (std::uint32_t v : s.selected) {
        int x0, x1, y0, y1;
        node_pixel_rect(s.layout, v, x0, x1, y0, y1);
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x)
                if (x < x0 + 2 || x >= x1 - 2 || y < y0 + 2 || y >= y1 - 2) put(s.plot_x + x, s.plot_y + y, kSelect);
    }
    // Gray-level axis: a bar of the levels, ticks and labels.
    const int bar_x0 = s.plot_x - 14, bar_x1 = s.plot_x - 4;
    for (int r = 0; r < s.plot_h; ++r) {
        const std::uint8_t g = gray8(s.bit_depth, level_at(s.layout, r + 0.5));
        for (int x = bar_x0; x < bar_x1; ++x) put(x, s.plot_y + r, Rgb{g, g, g});
    }
    for (const Tick& t : axis_ticks(s)) {
        for (int x = bar_x0 - 4; x < bar_x0; ++x) put(x, t.y, kInk);
        const std::string label = std::to_string(t.level);
        draw_text(rgb.data(), W, H, bar_x0 - 6 - text_width(label), t.y - icicle_font::kCellH / 2, label, kInk);
    }
    // Legend: the colour map, its range, the attribute and the tree.
    for (int x = 0; x < s.legend_w; ++x) {
        const Rgb col = icicle_colormap(s.legend_w > 1 ? double(x) / (s.legend_w - 1) : 0.5);
        for (int y = 0; y < s.legend_h; ++y) put(s.legend_x + x, s.legend_y + y, col);
    }
    const int text_y = s.legend_y + s.legend_h + 1;
    draw_text(rgb.data(), W, H, s.legend_x, text_y, legend_lo(s), kInk);
    const std::string hi = legend_hi(s);
    draw_text(rgb.data(), W, H, s.legend_x + s.legend_w - text_width(hi), text_y, hi, kInk);
    draw_text(rgb.data(), W, H, s.legend_x + s.legend_w + 10, s.legend_y - 2, legend_name(s), kInk);
    draw_text(rgb.data(), W, H, s.legend_x + s.legend_w + 10, text_y, caption(s, c), kInk);
    return rgb;
}

std::string icicle_svg_defs() {
    std::string out = "<defs>\n";
    for (int axis = 0; axis < 2; ++axis) {
        out += axis == 0 ? "<linearGradient id=\"cushion-u\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\">"
                         : "<linearGradient id=\"cushion-v\" x1=\"0\" y1=\"0\" x2=\"0\" y2=\"1\">";
        // Black at opacity 1 - b(t) multiplies the colour under it by b(t).
        for (int k = 0; k <= 16; ++k) {
            const double t = k / 16.0;
            out += "<stop offset=\"" + fmt(t) + "\" stop-color=\"#000\" stop-opacity=\"" +
                   fmt(std::floor((1.0 - cushion_profile(t)) * 10000.0 + 0.5) / 10000.0) + "\"/>";
        }
        out += "</linearGradient>\n";
    }
    out += "<linearGradient id=\"colormap\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\">";
    for (int k = 0; k <= 32; ++k)
        out += "<stop offset=\"" + fmt(k / 32.0) + "\" stop-color=\"" + hex(icicle_colormap(k / 32.0)) + "\"/>";
    out += "</linearGradient>\n</defs>\n";
    return out;
}

std::string icicle_svg_body(const IcicleScene& s, const Channel& c) {
    const auto skel = skeleton_point_counts(c);
    const auto cps = control_point_counts(c);
    const NodeArrays& t = c.tree;
    const IcicleItems& it = s.items;
    // Nodes folded into each item (runs and flat nodes with no pixel of their own).
    std::vector<std::uint32_t> fold_offset(it.size() + 1, 0), fold_nodes(it.fold_node.size());
    for (auto k : it.fold_item) ++fold_offset[k + 1];
    for (std::size_t k = 0; k < it.size(); ++k) fold_offset[k + 1] += fold_offset[k];
    {
        std::vector<std::uint32_t> fill(fold_offset.begin(), fold_offset.end() - 1);
        for (std::size_t j = 0; j < it.fold_node.size(); ++j) fold_nodes[fill[it.fold_item[j]]++] = it.fold_node[j];
    }
    std::string out;
    out += "<g id=\"plot\" transform=\"translate(" + std::to_string(s.plot_x) + "," + std::to_string(s.plot_y) + ")\">\n";
    for (std::size_t k = 0; k < it.size(); ++k) {
        const std::uint32_t v = it.node[k];
        const std::string geom = "x=\"" + std::to_string(it.x0[k]) + "\" y=\"" + std::to_string(it.y0[k]) + "\" width=\"" +
                                 std::to_string(it.x1[k] - it.x0[k]) + "\" height=\"" + std::to_string(it.y1[k] - it.y0[k]) + "\"";
        std::string title;
        out += "<g";
        if (it.merged[k]) {
            std::string ids;
            for (std::uint32_t j = it.member_offset[k]; j < it.member_offset[k + 1]; ++j)
                ids += (ids.empty() ? "" : " ") + std::to_string(it.members[j]);
            std::uint64_t area = 0;
            for (std::uint32_t j = it.member_offset[k]; j < it.member_offset[k + 1]; ++j) area += t.area[it.members[j]];
            out += " class=\"merged\" data-nodes=\"" + ids + "\" data-parent=\"" + std::to_string(t.parent[v]) +
                   "\" data-total=\"" + std::to_string(it.merged_total[k]) + "\"";
            title = "merged: " + std::to_string(it.merged_total[k]) + " nodes too narrow to draw (" +
                    std::to_string(it.member_offset[k + 1] - it.member_offset[k]) +
                    " siblings and their descendants)\nparent " + std::to_string(t.parent[v]) + "\nsiblings " + ids +
                    "\narea " + std::to_string(area) + "\nlargest: " + node_title(s, c, v, skel, cps);
        } else {
            out += " class=\"node\" id=\"node-" + std::to_string(v) + "\" data-node=\"" + std::to_string(v) + "\"";
            if (v != s.layout.top) out += " data-parent=\"" + std::to_string(t.parent[v]) + "\"";
            out += " data-level=\"" + std::to_string(t.level[v]) + "\" data-area=\"" + std::to_string(t.area[v]) + "\"";
            title = node_title(s, c, v, skel, cps);
        }
        if (fold_offset[k + 1] > fold_offset[k]) {
            std::string ids;
            for (std::uint32_t j = fold_offset[k]; j < fold_offset[k + 1]; ++j)
                ids += (ids.empty() ? "" : " ") + std::to_string(fold_nodes[j]);
            out += " data-folded=\"" + ids + "\"";
            title += "\nalso here (no pixel of their own): " + ids + " and their descendants";
        }
        if (s.item_removed[k]) out += " opacity=\"" + fmt(kRemovedAlpha) + "\"";
        out += "><title>" + xml_escape(title) + "</title><rect " + geom + " fill=\"" + hex(to_rgb(at_full_value(s.item_color[k]))) + "\"/><rect " +
               geom + " fill=\"url(#cushion-u)\"/><rect " + geom + " fill=\"url(#cushion-v)\"/></g>\n";
    }
    for (std::uint32_t v : s.selected) {
        int x0, x1, y0, y1;
        node_pixel_rect(s.layout, v, x0, x1, y0, y1);
        const int w = x1 - x0, h = y1 - y0;
        out += "<g class=\"selected\" data-node=\"" + std::to_string(v) + "\"><title>" +
               xml_escape("selected " + node_title(s, c, v, skel, cps)) + "</title>";
        if (w >= 4 && h >= 4)
            out += "<rect x=\"" + std::to_string(x0 + 1) + "\" y=\"" + std::to_string(y0 + 1) + "\" width=\"" +
                   std::to_string(w - 2) + "\" height=\"" + std::to_string(h - 2) +
                   "\" fill=\"none\" stroke=\"#ff0000\" stroke-width=\"2\"/>";
        else
            out += "<rect x=\"" + std::to_string(x0) + "\" y=\"" + std::to_string(y0) + "\" width=\"" + std::to_string(w) +
                   "\" height=\"" + std::to_string(h) + "\" fill=\"#ff0000\"/>";
        out += "</g>\n";
    }
    out += "</g>\n";
    // Gray-level axis.
    const IcicleLayout& L = s.layout;
    const int bar_x0 = s.plot_x - 14;
    const int band = icicle_px(L.root_band);
    const std::uint8_t g_top = gray8(s.bit_depth, L.level_top), g_ext = gray8(s.bit_depth, L.level_extreme);
    out += "<g id=\"axis\" font-family=\"DejaVu Sans Mono, monospace\" font-size=\"11\" fill=\"" + hex(kInk) + "\">\n";
    out += "<title>gray level</title>\n";
    out += "<linearGradient id=\"graybar\" x1=\"0\" y1=\"0\" x2=\"0\" y2=\"1\"><stop offset=\"0\" stop-color=\"" +
           hex(Rgb{g_top, g_top, g_top}) + "\"/><stop offset=\"1\" stop-color=\"" + hex(Rgb{g_ext, g_ext, g_ext}) +
           "\"/></linearGradient>\n";
    out += "<rect x=\"" + std::to_string(bar_x0) + "\" y=\"" + std::to_string(s.plot_y) + "\" width=\"10\" height=\"" +
           std::to_string(band) + "\" fill=\"" + hex(Rgb{g_top, g_top, g_top}) + "\"/>\n";
    out += "<rect x=\"" + std::to_string(bar_x0) + "\" y=\"" + std::to_string(s.plot_y + band) +
           "\" width=\"10\" height=\"" + std::to_string(s.plot_h - band) + "\" fill=\"url(#graybar)\"/>\n";
    for (const Tick& tk : axis_ticks(s)) {
        out += "<line x1=\"" + std::to_string(bar_x0 - 4) + "\" y1=\"" + fmt(tk.y + 0.5) + "\" x2=\"" +
               std::to_string(bar_x0) + "\" y2=\"" + fmt(tk.y + 0.5) + "\" stroke=\"" + hex(kInk) + "\"/>";
        out += "<text x=\"" + std::to_string(bar_x0 - 6) + "\" y=\"" + std::to_string(tk.y + 4) +
               "\" text-anchor=\"end\">" + std::to_string(tk.level) + "</text>\n";
    }
    out += "</g>\n";
    // Legend.
    const int text_y = s.legend_y + s.legend_h + 12;
    out += "<g id=\"legend\" font-family=\"DejaVu Sans Mono, monospace\" font-size=\"11\" fill=\"" + hex(kInk) + "\">\n";
    out += "<rect x=\"" + std::to_string(s.legend_x) + "\" y=\"" + std::to_string(s.legend_y) + "\" width=\"" +
           std::to_string(s.legend_w) + "\" height=\"" + std::to_string(s.legend_h) + "\" fill=\"url(#colormap)\"/>\n";
    out += "<text x=\"" + std::to_string(s.legend_x) + "\" y=\"" + std::to_string(text_y) + "\">" + legend_lo(s) + "</text>\n";
    out += "<text x=\"" + std::to_string(s.legend_x + s.legend_w) + "\" y=\"" + std::to_string(text_y) +
           "\" text-anchor=\"end\">" + legend_hi(s) + "</text>\n";
    out += "<text x=\"" + std::to_string(s.legend_x + s.legend_w + 10) + "\" y=\"" + std::to_string(s.legend_y + 9) + "\">" +
           xml_escape(legend_name(s)) + "</text>\n";
    out += "<text x=\"" + std::to_string(s.legend_x + s.legend_w + 10) + "\" y=\"" + std::to_string(text_y) + "\">" +
           xml_escape(caption(s, c)) + "</text>\n";
    out += "</g>\n";
    return out;
}

std::string icicle_svg_document(const IcicleScene& s, const Channel& c, const std::string& png_base64, int image_w,
                                int image_h) {
    const bool with_image = !png_base64.empty();
    const int offset = with_image ? image_w + 16 : 0;
    const int W = s.width + offset;
    const int H = with_image ? std::max(s.height, image_h + 16) : s.height;
    std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    out += "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" width=\"" +
           std::to_string(W) + "\" height=\"" + std::to_string(H) + "\" viewBox=\"0 0 " + std::to_string(W) + " " +
           std::to_string(H) + "\" shape-rendering=\"crispEdges\">\n";
    out += icicle_svg_defs();
    out += "<rect width=\"" + std::to_string(W) + "\" height=\"" + std::to_string(H) + "\" fill=\"#ffffff\"/>\n";
    if (with_image)
        out += "<image id=\"image\" x=\"8\" y=\"8\" width=\"" + std::to_string(image_w) + "\" height=\"" +
               std::to_string(image_h) + "\" style=\"image-rendering:pixelated\" xlink:href=\"data:image/png;base64," +
               png_base64 + "\"/>\n";
    out += "<g id=\"icicle\"" + (offset ? " transform=\"translate(" + std::to_string(offset) + ",0)\"" : std::string()) + ">\n";
    out += icicle_svg_body(s, c);
    out += "</g>\n</svg>\n";
    return out;
}

}  // namespace spt

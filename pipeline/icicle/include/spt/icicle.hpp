// Icicle plots of a component tree (DESIGN.md §4.6; the paper §3.1, Fig. 6-9) and the
// pixel -> node chain query (`locate`).
//
// Layout (exact, in plot pixels, origin at the plot's top-left corner):
//  - the top node (the root, or the --zoom node) spans the full width, in a band of
//    `root_band` px at the top ending at its own level;
//  - every other node n sits under its parent p: x-range of width W * area[n] / area[top],
//    children packed left to right from the parent's left edge: first those at least
//    `min_item_px` wide, then the narrower ones, each group in spatial order (bbox x0, bbox y0,
//    id), so that the narrow ones form one run at the right; y-range from y(level[p]) to y(level[n]), where
//    y(l) = root_band + (H - root_band) * |l - level[top]| / max |level - level[top]| over the
//    subtree (levels grow downwards for a max-tree, shrink for a min-tree).
// Drawing (PNG and SVG alike): integer pixel edges px(x) = floor(x + 0.5), so shared edges stay
// shared and rectangles never overlap. Children narrower than `min_item_px` are merged, per run
// of consecutive narrow siblings, into one item spanning the run's x-range (at least the one
// pixel column after the run's left edge when that column is free; otherwise the run is folded
// into the item on its left) and from the parent's
// level to the extreme level reached in the run's subtrees (never dropped: every node keeps its
// exact layout, and the SVG title of a merged item lists its nodes). No borders: each item is
// filled with an HSV base colour whose V is replaced by the cushion b(u) * b(v), b the cubic
// Bezier with control values 0.9, 0.9, 0.9, 0.45 (u left to right, v top to bottom).
// Everything is deterministic (no threads, integer pixel edges, tabulated colour map).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "spt/document.hpp"
#include "spt/channel_option.hpp"
#include "spt/node_list.hpp"
#include "spt/render.hpp"

namespace spt {

// ---- Layout ----

struct IcicleLayout {
    std::uint32_t top = 0;                 // the node drawn across the full width
    double width = 0, height = 0;          // plot area in px
    double root_band = 0;                  // px height of the top node's band
    TreeKind kind = TreeKind::Max;
    std::uint16_t level_top = 0;           // level at y = root_band
    std::uint16_t level_extreme = 0;       // level at y = height (deepest of the subtree)
    std::vector<std::uint8_t> in_plot;     // per node: 1 = in top's subtree (top included)
    std::vector<double> x0, x1, y0, y1;    // per node, valid where in_plot
    std::vector<std::uint32_t> order_offset, order;  // CSR: children of each node, left to right

    double y_of_level(std::uint16_t level) const;
};

// Throws spt::Error(kExitData) on a malformed tree (sizes, parent order), kExitUsage on a bad top.
IcicleLayout layout_icicle(const NodeArrays& tree, TreeKind kind, std::uint32_t top, double width, double height,
                           double root_band, double min_item_px = 1.0);

// Pixel edge of an exact coordinate (half up).
int icicle_px(double x);

// Drawable items after merging narrow runs; half-open integer rects in plot pixels.
struct IcicleItems {
    std::vector<int> x0, x1, y0, y1;
    std::vector<std::uint32_t> node;           // the node, or a merged run's largest member (ties: lowest id)
    std::vector<std::uint8_t> merged;          // 1 = a run of narrow siblings (with their subtrees)
    std::vector<std::uint32_t> member_offset;  // CSR over items: the run's sibling nodes (1 for a plain item)
    std::vector<std::uint32_t> members;
    std::vector<std::uint32_t> merged_total;   // nodes represented (run members and all their descendants)
    // Runs with no free pixel column, folded into the item on their left (previous sibling or
    // parent), and wide nodes less than a pixel tall, folded into the item above (their
    // children are still drawn): pairs (item, node), in drawing order.
    std::vector<std::uint32_t> fold_item, fold_node;
    std::size_t size() const { return node.size(); }
};

IcicleItems icicle_items(const IcicleLayout& layout, const NodeArrays& tree, double min_item_px);

// ---- Colour ----

enum class ColorBy { Area, Perimeter, Circularity, Complexity, Level, SkeletonPoints, ControlPoints };
ColorBy parse_color_by(const std::string& name);  // throws kExitUsage
std::string color_by_name(ColorBy by);
bool color_by_log(ColorBy by);  // counts are mapped on a log10(1 + v) scale

// Per-node attribute values (throws kExitData if the channel lacks skeletons / splines).
std::vector<double> node_attribute(const Channel& channel, ColorBy by);
std::vector<std::uint64_t> skeleton_point_counts(const Channel& channel);  // empty without skeletons
std::vector<std::uint64_t> control_point_counts(const Channel& channel);   // empty without splines

struct Rgb {
    std::uint8_t r = 0, g = 0, b = 0;
};
// Iso-luminant colour map (CIELAB L* = 70, C* = 36, hue 255 -> 40 deg), t in [0, 1].
Rgb icicle_colormap(double t);
// The cushion profile: cubic Bezier with control values 0.9, 0.9, 0.9, 0.45, t in [0, 1].
double cushion_profile(double t);

// ---- Scene: layout + items + colours + panel geometry ----

struct IcicleOptions {
    int width = 1024, height = 600;  // the icicle panel: axis + plot + legend
    ColorBy color_by = ColorBy::Area;
    std::uint32_t zoom = 0;          // top node
    std::vector<std::uint32_t> selected;
    double min_item_px = 1.0;
    int bit_depth = 8;
};

struct IcicleScene {
    int width = 0, height = 0;                      // panel size
    int plot_x = 0, plot_y = 0, plot_w = 0, plot_h = 0;
    int legend_x = 0, legend_y = 0, legend_w = 0, legend_h = 0;
    int bit_depth = 8;
    ColorBy color_by = ColorBy::Area;
    double attr_lo = 0, attr_hi = 0;                // range of the mapped values over the plot
    IcicleLayout layout;
    IcicleItems items;
    std::vector<Rgb> item_color;                    // base colour of each item (before the cushion)
    std::vector<std::uint8_t> item_removed;         // 1 = drawn translucent
    std::vector<std::uint32_t> selected;            // selected nodes inside the plot, ascending
    std::vector<double> attribute;                  // per node, raw value
};

IcicleScene build_icicle_scene(const Channel& channel, const IcicleOptions& options);

// The panel as RGB8 (width * height * 3), background white.
std::vector<std::uint8_t> rasterize_icicle(const IcicleScene& scene, const Channel& channel);

// The panel as SVG elements (no <svg> wrapper): one <g> per item with a <title>.
std::string icicle_svg_body(const IcicleScene& scene, const Channel& channel);
// The <defs> the body refers to (cushion gradients).
std::string icicle_svg_defs();
// A complete SVG document of the panel, optionally with an embedded PNG image to its left.
std::string icicle_svg_document(const IcicleScene& scene, const Channel& channel,
                                const std::string& image_png_base64 = {}, int image_w = 0, int image_h = 0);

std::string base64_encode(std::span<const std::uint8_t> bytes);

// Text in the bundled bitmap font (DejaVu Sans Mono 11 px) blended into an RGB8 buffer.
void draw_text(std::uint8_t* rgb, int w, int h, int x, int y_top, const std::string& text, Rgb color);
int text_width(const std::string& text);

// ---- Node lists ----

// parse_node_list: spt/node_list.hpp, pick_channel: spt/channel_option.hpp (shared with
// reconstruct and augment).

// ---- locate ----

// Chain of nodes containing pixel (x, y), deepest first, ending at the root.
// From the pixel map (lossless containers): pixel_node[y * w + x] and its ancestors.
std::vector<std::uint32_t> locate_from_pixel_map(const Channel& channel, std::uint32_t w, std::uint32_t h,
                                                 std::uint32_t x, std::uint32_t y);
// From the splines: the node the renderer paints at the pixel (among the nodes with splines, not
// removed, whose rendered shape covers it: the highest level for a max-tree, lowest for a
// min-tree, ties to the highest id; the root if none), then its ancestors.
// `boxes` (optional, from build_bbox_cache) saves recomputing the nodes' bboxes per pixel.
std::vector<std::uint32_t> locate_from_splines(const Channel& channel, std::uint32_t w, std::uint32_t h,
                                               std::uint32_t x, std::uint32_t y,
                                               const std::vector<PixelRect>* boxes = nullptr);

}  // namespace spt

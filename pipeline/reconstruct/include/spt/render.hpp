// Reconstruction: spline-tree channel -> image (DESIGN.md §4.4).
//
// A node's shape is the union of discs (px - x)^2 + (py - y)^2 <= (r + 0.5)^2 over dense
// samples of its splines (pixel centres at integers; a sample with r + 0.5 < 0 is skipped,
// non-finite samples are skipped). The union is built from per-row spans (one chord per disc
// row, merged into a running span per row), so there is no per-pixel work.
// Every function is deterministic and independent of the thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "spt/bspline.hpp"
#include "spt/document.hpp"

namespace spt {

inline constexpr double kDefaultSampleSpacing = 0.5;
// Upper bound on samples per spline (guards against absurd coordinates in bad input).
inline constexpr std::size_t kMaxSamplesPerSpline = std::size_t{1} << 20;
// Samples one node may take beyond 64 per pixel of the rendered rectangle (more is refused as
// damage: control points far outside the image).
inline constexpr std::size_t kMaxSamplesPerNode = std::size_t{1} << 22;

// Half-open pixel rectangle [x0, x1) x [y0, y1).
struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool empty() const { return x1 <= x0 || y1 <= y0; }
};

PixelRect intersect(const PixelRect& a, const PixelRect& b);
PixelRect unite(const PixelRect& a, const PixelRect& b);  // smallest rect holding both (empty ignored)

// Dense samples of one spline, appended to `out` (not cleared). For degree >= 1 consecutive
// samples are at most max_spacing_px apart in (x, y) and both end points are included
// (uniform start refined by bisection). Degree 0 is piecewise constant: its image is exactly
// its control points, which are emitted once each. Samples are capped at kMaxSamplesPerSpline.
void sample_spline(int degree, const float* cx, const float* cy, const float* cr, int n,
                   double max_spacing_px, std::vector<SplinePoint>& out);

// Samples for the union of discs: like sample_spline, but the allowed gap grows with the local
// disc radius R = r + 0.5 as sqrt(8 kScallopDepth R) (never below max_spacing_px), so that the
// scallops between consecutive discs stay within kScallopDepth px of the swept shape while
// thick parts of a branch need far fewer discs.
// With a `view` (the rectangle whose pixels are wanted), the parts of the spline whose discs
// cannot reach it are left out (each knot span halved while the widened box of a piece's Bezier
// control points misses the view), and the rest is sampled part by part; a spline with every
// control point within 64 px of the view is sampled whole, as without one. Every renderer of an
// image passes the image as the view, so they all get the same samples.
inline constexpr double kScallopDepth = 0.125;
void sample_spline_discs(int degree, const float* cx, const float* cy, const float* cr, int n,
                         double max_spacing_px, std::vector<SplinePoint>& out, const PixelRect* view = nullptr);

// The samples of node `node` for the pixels of `view` (the image, or the domain of a shape moved
// off it), its splines in order, appended to `out`: splines whose conservative bbox (control
// points +- max r + 0.5) misses the view are skipped, and the others are sampled by
// sample_spline_discs with it as their view.
void sample_node(const Splines& splines, std::uint32_t node, double max_spacing_px,
                 const PixelRect& view, std::vector<SplinePoint>& out);

// Node shape: pixels of bbox [x0, x0+width) x [y0, y0+height), row-major, 1 = inside.
// An empty shape has width == height == 0.
struct NodeMask {
    int x0 = 0, y0 = 0, width = 0, height = 0;
    std::vector<std::uint8_t> inside;
    bool empty() const { return width == 0 || height == 0; }
    bool at(int x, int y) const {  // image coordinates; false outside the bbox
        return x >= x0 && y >= y0 && x < x0 + width && y < y0 + height &&
               inside[static_cast<std::size_t>(y - y0) * static_cast<std::size_t>(width) +
                      static_cast<std::size_t>(x - x0)] != 0;
    }
};

// The span rasterizer's row kernel: eight disc rows at a time with AVX-512, four with AVX2,
// or one at a time; the best the CPU has is the default. All give the same pixels (tests
// check every available one against the naive renderer). set_row_kernel (process-wide, for
// tests and benchmarks) never selects more than the CPU has.
enum class RowKernel { Scalar, Avx2, Avx512 };
RowKernel best_row_kernel();
void set_row_kernel(RowKernel kernel);
RowKernel row_kernel();

// Reusable buffers (one per thread).
struct RasterScratch {
    std::vector<SplinePoint> samples;
    std::vector<double> rows;  // raster_runs scratch
};

// Shape of `node` clipped to the image. Throws spt::Error(kExitData) on malformed offsets.
void rasterize_node(const Splines& splines, std::uint32_t node, int image_w, int image_h,
                    RasterScratch& scratch, NodeMask& out,
                    double max_spacing_px = kDefaultSampleSpacing);

// Reference: every disc filled pixel by pixel into a full image mask (image_w*image_h, 0/1),
// with exactly the same samples and disc predicate. Slow; for tests.
void naive_rasterize_node(const Splines& splines, std::uint32_t node, int image_w, int image_h,
                          std::vector<std::uint8_t>& full_mask,
                          double max_spacing_px = kDefaultSampleSpacing);

// Full-image binary mask (0/1) of one node's shape.
std::vector<std::uint8_t> node_mask(const Splines& splines, std::uint32_t node, int image_w,
                                    int image_h, double max_spacing_px = kDefaultSampleSpacing);

struct RenderOptions {
    int threads = 0;                       // 0 = all cores
    double max_spacing_px = kDefaultSampleSpacing;
    // Optional node filter: if non-empty (size = node count), only nodes with subset[n] != 0
    // are painted (in addition to the removed[] filter). The root is always the floor.
    std::span<const std::uint8_t> node_subset{};
    // SDMD smooth-gradient interpolation between consecutive levels (off by default).
    bool interpolate = false;
};

// Conservative per-node bbox of the shape from control points (convex hull property):
// [min x - R, max x + R] etc. with R = max r + 0.5, clipped to the image; empty for nodes
// without splines. Cheap (O(control points)); used to pick the nodes a region touches.
struct NodeBBoxCache {
    std::vector<PixelRect> box;  // per node
};
NodeBBoxCache build_bbox_cache(const Splines& splines, std::size_t node_count, int image_w,
                               int image_h);
PixelRect node_bbox(const Splines& splines, std::uint32_t node, int image_w, int image_h);
// Refresh one node's entry after its control points changed.
void update_bbox_cache(NodeBBoxCache& cache, const Splines& splines, std::uint32_t node,
                       int image_w, int image_h);

// The exact bounding box of the pixels rasterize_node covers (clipped to the image; empty when
// it covers none), in O(samples) without rasterizing: a disc's widest row is the one nearest its
// centre, and so is its tallest column. Sampling stops, spline by spline, once the box reaches
// past `limit` (when given): for a containment test the rest does not matter.
PixelRect node_shape_extent(const Splines& splines, std::uint32_t node, int image_w, int image_h,
                            const PixelRect* limit = nullptr, double max_spacing_px = kDefaultSampleSpacing);
// The same within `domain` instead of the image (which may lie anywhere, e.g. around a shape
// moved off the image).
PixelRect node_shape_extent(const Splines& splines, std::uint32_t node, const PixelRect& domain,
                            const PixelRect* limit = nullptr, double max_spacing_px = kDefaultSampleSpacing);

// Painter's algorithm: every pixel starts at the root level; every kept node except the root
// is painted with its level in ascending level order (Max) / descending (Min), ties by node
// index. Computed as "extreme level over covering nodes" (identical result), parallel over
// nodes with per-thread buffers. Result is w*h levels, row-major.
std::vector<std::uint16_t> render_channel(const Channel& channel, int w, int h,
                                          const RenderOptions& options = {});

// Reference painter: sorts the kept nodes and paints each node's naive mask in order.
std::vector<std::uint16_t> naive_render_channel(const Channel& channel, int w, int h,
                                                const RenderOptions& options = {});

// Re-renders only the pixels of `region` (clipped to the image) of `image` (w*h) from the
// current channel, considering only nodes whose cached bbox intersects it. `cache` may be
// null (then bboxes are computed on the fly). With options.interpolate the whole image is
// rendered and the region copied (interpolation is not local).
void render_region(const Channel& channel, int w, int h, PixelRect region,
                   const RenderOptions& options, std::uint16_t* image,
                   const NodeBBoxCache* cache = nullptr);

// ---- Shape cache (interactive editing) ----
//
// Every node's rasterized shape, kept so that re-rendering a region after an edit composites
// stored runs instead of re-sampling and re-rasterizing every node over the region. The runs
// come from the same samples and span rasterizer as render_channel (whole-image clip), so a
// cached render is pixel-identical to render_channel.
//
// The cache depends only on the geometry (splines), the image size and the sample spacing.
// Levels, removed[], node_subset and the tree kind are read at render time: removing,
// restoring, relevelling or filtering nodes needs no cache update, moving a node's control
// points needs update_shape_cache. The root (node 0) is never painted, so its shape is not
// stored (its bbox is).
//
// Memory (shape_cache_bytes): 12 bytes per run (one per row of a simple shape, more where a
// row crosses the shape several times) + 56 bytes per node (two PixelRects and a vector
// header), plus allocator overhead. The paper camera container (512x512, 4354 nodes, ~127
// overlapping nodes per pixel on average) holds 0.50 M runs: 6.2 MB.

// Pixels [x_begin, x_end) of row y (image coordinates, clipped to the image).
struct ShapeRun {
    std::int32_t y = 0, x_begin = 0, x_end = 0;
};

struct ShapeCache {
    int width = 0, height = 0;                 // image size the runs are clipped to
    double max_spacing_px = kDefaultSampleSpacing;
    std::vector<PixelRect> box;                // per node: node_bbox (conservative)
    std::vector<PixelRect> extent;             // per node: tight bounds of its runs (empty: none)
    std::vector<std::vector<ShapeRun>> runs;   // per node: rows ascending, runs left to right
};

// Rasterizes every node of the channel (parallel over nodes with options.threads; the result
// does not depend on the thread count). Uses options.max_spacing_px and options.threads only.
ShapeCache build_shape_cache(const Channel& channel, int w, int h, const RenderOptions& options = {});

// Re-rasterizes `node` after its control points changed and refreshes its bbox (a big node on
// up to `threads` threads, 0 = all cores; same runs for any count). Returns the pixels the
// change can affect: the union of the node's old and new run extents (a tight region for
// render_region; pixels covered by neither shape keep their value).
PixelRect update_shape_cache(ShapeCache& cache, const Channel& channel, std::uint32_t node, int w,
                             int h, int threads = 0);

// Heap bytes held by the cache (vector capacities included).
std::size_t shape_cache_bytes(const ShapeCache& cache);

// render_region from cached runs only: no sampling, no rasterization. The painted nodes
// (removed[], node_subset, root floor) and their order (Max/Min, ties) are those of
// render_channel, so the region equals render_channel's pixels. Cost ~ the cached runs meeting
// the region (front-to-back painting, each pixel written once); regions of 64 K pixels and
// more use options.threads. `cache` must match the channel's node count, w x h and
// options.max_spacing_px (else spt::Error kExitData). With options.interpolate it falls back
// to the uncached full render (interpolation is not local).
void render_region(const Channel& channel, int w, int h, PixelRect region,
                   const RenderOptions& options, std::uint16_t* image, const ShapeCache& cache);

// The node whose union of discs covers pixel (x, y) (same discs and predicate as the renderer),
// by one of two rules; 0 (the root) when no node covers it or the pixel is outside the image.
//   Painted: the node reconstruct paints there (removed nodes skipped; the covering node painted
//            last, i.e. of highest index: nodes are painted in tree order). For `locate`.
//   Deepest: the node of largest tree depth, removed nodes included (the later one on ties), so
//            that an edit selector can also pick what was removed. For `edit`.
// `boxes` (a bbox cache of the channel, optional) skips nodes whose bbox misses the pixel.
enum class CoverRule { Painted, Deepest };
std::uint32_t covering_node(const Channel& channel, int w, int h, int x, int y, CoverRule rule,
                            const std::vector<PixelRect>* boxes = nullptr);

// ---- Overlays for the linked view (all on a caller-provided RGB8 buffer, w*h*3) ----

struct Rgb8 {
    std::uint8_t r = 0, g = 0, b = 0;
};

// Gray levels (bit_depth 8 or 16) -> RGB8 gray.
void gray_to_rgb8(const std::uint16_t* levels, int w, int h, int bit_depth, std::uint8_t* rgb);

// Paints the selected nodes' shapes with `color` blended at `opacity` (1 = replace).
void highlight_nodes(const Splines& splines, std::span<const std::uint32_t> nodes, int w, int h,
                     std::uint8_t* rgb, Rgb8 color = {255, 0, 0}, double opacity = 1.0,
                     double max_spacing_px = kDefaultSampleSpacing);

// Colour used for a spline of a degree: 0 gray, 1 blue, 2 green, 3 orange.
Rgb8 degree_color(int degree);

// Dense polyline of each spline of the nodes (the pixel nearest each sample), coloured by
// degree unless `color` is given.
void overlay_splines(const Splines& splines, std::span<const std::uint32_t> nodes, int w, int h,
                     std::uint8_t* rgb, const Rgb8* color = nullptr);

// Control points as filled squares of side 2*half_size+1, coloured by the spline's degree.
void overlay_control_points(const Splines& splines, std::span<const std::uint32_t> nodes, int w,
                            int h, std::uint8_t* rgb, int half_size = 1);

}  // namespace spt

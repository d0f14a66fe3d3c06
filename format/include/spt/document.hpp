// The in-memory form of a spline-tree container: plain structs of arrays that every stage
// reads and transforms. format/ serializes exactly this; pipeline/ stages fill it in.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace spt {

// Largest image (width * height, and either side) that the tools take in and containers hold:
// the tree builder's limit, and the default of --max-pixels.
inline constexpr std::uint64_t kMaxImagePixels = std::uint64_t{1} << 28;

enum class TreeKind : std::uint8_t { Max = 0, Min = 1 };

// One channel's component tree. Nodes are topologically sorted: parent[i] < i for every
// i > 0, and node 0 is the root (parent[0] == 0). Coordinates are pixel indices; a bbox is
// [x0, x1) x [y0, y1).
struct NodeArrays {
    std::vector<std::uint32_t> parent;
    std::vector<std::uint16_t> level;      // gray level of the node (8- or 16-bit scale)
    std::vector<std::uint64_t> area;       // pixels in the node's full CC (node + descendants)
    std::vector<std::uint32_t> x0, y0, x1, y1;
    std::vector<std::uint64_t> perimeter;  // pixel edges between the CC and its outside (image border counts)
    std::vector<std::uint32_t> depth;      // root = 0
    // Children in CSR order, derived from parent (ascending child index).
    std::vector<std::uint32_t> child_offset;  // size n + 1
    std::vector<std::uint32_t> children;      // size n - 1

    std::size_t size() const { return parent.size(); }
};

// Intermediate skeletons: per node, branches of (x, y, r) samples in pixel coordinates
// (pixel centres are integers), r = distance to the boundary.
struct Skeletons {
    std::vector<std::uint32_t> node_branch_offset;   // size n + 1
    std::vector<std::uint32_t> branch_point_offset;  // size branches + 1
    std::vector<float> x, y, r;                      // size points
};

// Per node, its branches as clamped B-splines over (x, y, r) with uniform clamped knots
// (implied by degree and control-point count, so only degree and control points are stored).
struct Splines {
    std::vector<std::uint32_t> node_spline_offset;  // size n + 1
    std::vector<std::uint8_t> degree;               // size splines
    std::vector<std::uint32_t> spline_cp_offset;    // size splines + 1
    std::vector<float> x, y, r;                     // control points
};

struct Channel {
    std::string name;  // "Y", "Cb", "Cr", "A" or "gray"
    TreeKind kind = TreeKind::Max;
    std::uint8_t connectivity = 8;  // 4 or 8
    NodeArrays tree;
    std::vector<std::uint32_t> pixel_node;  // width*height node ids, empty unless lossless
    std::vector<std::uint8_t> removed;      // per node 0/1 (edits), empty = nothing removed
    bool has_skeletons = false;
    Skeletons skeletons;
    bool has_splines = false;
    Splines splines;
};

struct Document {
    std::uint32_t width = 0, height = 0;
    std::uint8_t bit_depth = 8;        // 8 or 16: scale of the levels
    std::string color_model = "gray";  // "gray", "gray+alpha", "ycbcr", "ycbcr+alpha"
    nlohmann::json meta = nlohmann::json::object();  // parameters, provenance (canonical JSON)
    std::vector<Channel> channels;
    std::vector<std::string> edits;  // applied edit scripts (canonical JSON text), in order

    // Archival form (set by `pack`): SPLN control points stored quantized to quant_step pixels
    // and entropy-coded with the smaller of Draco and delta+zstd; the pixel map is kept only
    // when `lossless`. A packed document read back has its control points on that grid.
    bool packed = false;
    bool lossless = false;
    double quant_step = 0.125;
};

// Rebuild child_offset/children from parent (stable: ascending child index). The counts go two
// places up, so that after the prefix sums child_offset[p + 1] is where p's children start; the
// fill moves it to where they end, which is its final value (no cursor array).
inline void build_children(NodeArrays& tree) {
    const std::size_t n = tree.size();
    tree.child_offset.assign(n + 2, 0);
    for (std::size_t i = 1; i < n; ++i) ++tree.child_offset[tree.parent[i] + 2];
    for (std::size_t i = 2; i < n + 2; ++i) tree.child_offset[i] += tree.child_offset[i - 1];
    tree.children.resize(n > 0 ? n - 1 : 0);
    for (std::size_t i = 1; i < n; ++i)
        tree.children[tree.child_offset[tree.parent[i] + 1]++] = static_cast<std::uint32_t>(i);
    tree.child_offset.pop_back();
}

}  // namespace spt

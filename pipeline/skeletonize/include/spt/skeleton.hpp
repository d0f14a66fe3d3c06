// Per-node skeleton of a binary shape: boundary -> arc-length parameterization -> exact Euclidean
// feature transform -> collapsed-boundary importance and saliency -> thin, filter -> branches.
//
// Radius convention: feature sites are the OUTSIDE pixels 4-adjacent to the shape (the pixels just
// across each boundary crack; arc length is measured along their chain). With D the squared
// distance from a skeleton point to its nearest site, r = sqrt(D - 0.75) - 0.5, so the rebuilt disc
//     (px - x)^2 + (py - y)^2 <= (r + 0.5)^2 = D - 0.75
// holds exactly the lattice points strictly closer than the nearest outside pixel: the maximal
// inscribed digital disc (never spills outside, and reproduces e.g. a digital disc exactly). The
// margin 0.25 below D (squared lattice distances from a point are spaced by 1) keeps the discs
// interpolated between consecutive points (polyline / spline rendering) from touching outside pixels
// at exactly the limit distance. "Radius 0" (dropped unless keep_zero_radius) means a boundary
// pixel, D = 1, r = 0: the disc covers just that pixel.
//
// Points are on pixel centres (integers) or, for even-width parts, on half-integer positions: a
// skeleton pixel whose mirror pixel across the medial line (a shape neighbour at the same distance)
// is not on the skeleton moves to their midpoint when that is farther from the outside.
// Thin parts: a pixel whose two opposite 4-neighbours are both outside (a 1-pixel-wide line) takes
// the boundary distance between those two as its importance, so 1-px lines get a skeleton.
// Spur pruning removes terminal branches whose discs add (almost) no pixels (spur_max_loss).
//
// Output order (deterministic): branches starting at graph nodes (end points, junctions, isolated
// pixels) in raster order of the node (and, per node, in the fixed neighbour order
// NW, N, NE, W, E, SW, S, SE), then closed loops without junctions in raster order of their first
// pixel. A branch between two graph nodes starts at the node met first in raster order. Junction
// pixels appear in every incident branch; a loop starts and ends at the same pixel.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace spt {

struct SkeletonParams {
    double saliency = 1.0;          // keep pixels with importance / radius >= saliency (sigma)
    double importance_floor = 2.0;  // ... and importance > this (boundary arc length, pixels)
    double min_fragment_px = 0;     // drop 8-connected skeleton fragments with fewer pixels (after
                                    // thinning and spur pruning); the fragment holding the deepest
                                    // pixel is always kept
    // The fragment threshold is min(min_fragment_px, min_fragment_rel * sqrt(shape area)): an
    // image-relative min_fragment_px would otherwise erase every skeleton part of a small shape
    // but the deepest one.
    double min_fragment_rel = 0.25;
    // Spur pruning: a terminal branch (end point to junction) is removed if at most this many
    // lattice points of its discs lie outside the discs of its junction and the other skeleton
    // pixels within 2 px of the junction: coverage is kept, the branch count drops. < 0 disables.
    int spur_max_loss = 1;
    bool eight_connected = true;    // shape connectivity (decides diagonal saddles when tracing contours)
    bool keep_zero_radius = false;  // keep skeleton pixels with r == 0 (the reference drops them)
    bool fallback_point = true;     // if nothing survives, emit one 1-point branch at the deepest pixel
};

// A cropped binary shape: inside[y * width + x] != 0 means shape pixel. Pixels outside the crop
// count as outside. origin = image coordinates of crop pixel (0, 0).
struct ShapeView {
    const std::uint8_t* inside = nullptr;
    int width = 0, height = 0;
    int origin_x = 0, origin_y = 0;
};

// Branches as a CSR list of points in image coordinates (pixel centres at integer coordinates).
// Branch b has points [branch_point_offset[b], branch_point_offset[b + 1]).
struct BranchList {
    std::vector<std::uint32_t> branch_point_offset{0};
    std::vector<float> x, y, r;

    std::size_t branch_count() const { return branch_point_offset.size() - 1; }
    void clear() {
        branch_point_offset.assign(1, 0);
        x.clear();
        y.clear();
        r.clear();
    }
};

// Reusable buffers: after the first few shapes of a given size the hot path does not allocate.
// One per thread.
struct SkeletonScratch {
    int pw = 0, ph = 0;                    // padded size (width + 2, height + 2)
    std::vector<std::uint8_t> mask;        // padded shape (0/1)
    std::vector<std::uint8_t> cracks;      // per pixel: bit s set = side s (top,right,bottom,left) is a boundary crack not yet traced
    std::vector<std::int32_t> boundary;    // indices of boundary pixels (raster order)
    std::vector<float> param;              // arc-length parameter of each boundary pixel
    std::vector<std::int32_t> contour;     // contour id of each boundary pixel
    std::vector<float> contour_length;     // total length of each contour
    std::vector<std::int32_t> col_site;    // EDT phase 1: row of the nearest site in the column
    std::vector<std::int32_t> site;        // EDT: index of the nearest boundary pixel
    std::vector<std::int32_t> dist2;       // EDT: squared distance to it
    std::vector<std::int32_t> env_col;     // EDT phase 2 lower envelope: parabola columns q
    std::vector<std::int64_t> env_f;       //   ... and their g_q^2 + q^2
    std::vector<std::uint8_t> skel;        // skeleton mask (padded)
    std::vector<std::int32_t> skel_list;   // skeleton pixel indices
    std::vector<std::int32_t> stack;       // explicit DFS stack
    std::vector<std::int32_t> fragment;    // pixels of the current fragment
    std::vector<std::uint8_t> visited;     // tracing marks
    std::vector<std::array<int, 3>> support;  // spur pruning: discs (x, y, max squared distance)
};

// Computes the skeleton of `shape` and APPENDS its branches to `out`.
// Throws spt::Error (invalid input) for a null pointer with non-zero size or negative sizes.
void skeletonize_shape(const ShapeView& shape, const SkeletonParams& params, SkeletonScratch& scratch,
                       BranchList& out);

}  // namespace spt

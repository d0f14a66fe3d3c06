// Edit scripts (docs/edit.md, schemas/edit.schema.json): a versioned JSON list of operations,
// each with a node selector and, for local edits, an optional control-point region. Parsed
// and checked completely before anything is applied, so a bad script never half-edits.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace spt::edit {

inline constexpr int kScriptVersion = 1;

struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool contains(double v) const { return v >= lo && v <= hi; }
};

enum class Attribute : std::uint8_t { Area, AreaFraction, Perimeter, Circularity, Complexity, Level, Depth };

struct Predicate {
    Attribute attribute;
    Range range;
};

enum class SelectorKind : std::uint8_t {
    All, Ids, Pixel, Descendants, Ancestors, Levels, Where, Layers, Inside, Union, Intersect, Minus,
};

// A node selector; evaluated per channel to a 0/1 mask over that channel's nodes.
struct Selector {
    SelectorKind kind = SelectorKind::All;
    std::string path;                   // JSON path, for errors found when evaluating
    std::vector<std::uint32_t> ids;     // Ids
    double x = 0, y = 0;                // Pixel
    bool has_at_level = false;          // Pixel: the largest ancestor still at or beyond this level
    int at_level = 0;
    bool include_self = true;           // Descendants / Ancestors
    Range levels;                       // Levels
    std::vector<Predicate> predicates;  // Where (all must hold)
    int layers = 0, interval = 5;       // Layers
    double rect[4] = {0, 0, 0, 0};      // Inside: x0, y0, x1, y1 (pixel coordinates, inclusive)
    std::vector<Selector> operands;     // Descendants/Ancestors (1), Union/Intersect (>= 1), Minus (2)
};

enum class RegionKind : std::uint8_t { Everywhere, Rect, Circle, Polygon };

// Where control points are touched: a point (x, y) is inside a rect when x0 <= x <= x1 and
// y0 <= y <= y1, inside a circle when its distance to the centre is <= radius, inside a
// polygon by the even-odd rule.
struct Region {
    RegionKind kind = RegionKind::Everywhere;
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // Rect
    double cx = 0, cy = 0, radius = 0;      // Circle
    std::vector<double> px, py;             // Polygon vertices
    bool contains(double x, double y) const;
};

// Inline: the local operations test every control point of the selection.
inline bool Region::contains(double x, double y) const {
    switch (kind) {
        case RegionKind::Everywhere: return true;
        case RegionKind::Rect: return x >= x0 && x <= x1 && y >= y0 && y <= y1;
        case RegionKind::Circle: return (x - cx) * (x - cx) + (y - cy) * (y - cy) <= radius * radius;
        case RegionKind::Polygon: {
            bool inside = false;
            for (std::size_t i = 0, j = px.size() - 1; i < px.size(); j = i++)
                if ((py[i] > y) != (py[j] > y) && x < (px[j] - px[i]) * (y - py[i]) / (py[j] - py[i]) + px[i])
                    inside = !inside;
            return inside;
        }
    }
    return false;
}

enum class OpKind : std::uint8_t {
    // global
    Remove, Restore, RemoveSubtree, Keep, SetLevel,
    // local (control points)
    DeletePoints, Translate, Rotate, Scale, ScaleRadii, OffsetRadii, SetDegree, InsertPoint,
    AddSpline, DeleteSplines, Copy, Paste, Perturb,
};

// The augmentation's random per-control-point perturbation (pipeline/augment), as an edit.
struct PerturbSpec {
    double displacement[2] = {-15, 15}, radius_scale[2] = {0.75, 1.5}, rotation[2] = {-15, 15}, scale[2] = {0.75, 1.5};
    double sigma_factor = 1.0;
    bool clamp = false;
    int centre = 0;  // 0 node, 1 selection, 2 image (spt::PerturbCentre)
    double coherence_px = 0;
    std::uint64_t seed = 0;
};

struct ControlPoint {
    float x, y, r;
};

struct Operation {
    OpKind kind = OpKind::Remove;
    std::string name;  // as written ("translate", ...)
    std::string path;  // "$.operations[3]"
    Selector nodes;    // default: all
    Region region;     // default: everywhere
    std::vector<std::string> channels;  // empty = every channel
    bool require_nonempty = true;       // an empty selection is an error unless "allow_empty"

    double dx = 0, dy = 0;              // translate, copy, paste: offset
    double cx = 0, cy = 0;              // rotate, scale: centre
    double degrees = 0;                 // rotate
    double sx = 1, sy = 1;              // scale
    bool scale_radii = true;            // scale
    double factor = 1;                  // scale_radii
    double offset = 0;                  // offset_radii
    int degree = 3;                     // set_degree, add_spline
    bool has_level = false;             // set_level: absolute level, else shift
    int level = 0, shift = 0;
    bool with_ancestors = false;        // keep
    double at_x = 0, at_y = 0;          // insert_point
    bool has_radius = false;            // insert_point
    double radius = 0;
    std::vector<ControlPoint> points;   // add_spline
    bool cut = false;                   // copy
    std::string source;                 // paste: other container (resolved path)
    Selector into;                      // paste: parent node in this container (default root)
    bool has_into = false;
    PerturbSpec perturb;                // perturb
};

struct Script {
    std::string file;       // where it came from (for messages)
    std::string canonical;  // the script as canonical JSON text (recorded in EDIT)
    std::string name;
    std::vector<Operation> operations;
};

// Parses and checks a script. Errors: spt::Error(kExitData) "FILE: $.operations[2].by: ...".
// Relative "source" paths resolve against the script's folder.
Script parse_script(const std::string& text, const std::string& file);
Script read_script(const std::string& path);  // file or "-" (stdin)

}  // namespace spt::edit

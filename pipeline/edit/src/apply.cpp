// Edit operations: global ones change node flags and levels, local ones the control points.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "spt/augment.hpp"
#include "spt/container.hpp"
#include "spt/cp_codec.hpp"
#include "spt/edit.hpp"
#include "spt/errors.hpp"

namespace spt::edit {
namespace {

using Mask = std::vector<std::uint8_t>;

[[noreturn]] void bad(const Script& script, const Operation& op, const std::string& message) {
    fail(kExitData, script.file + ": " + op.path + ": " + message);
}

// Largest storable coordinate magnitude (see check_storable) as a float bound for branch-free
// tests: |v| <= bound fails for NaN and, the bound being finite, for infinity.
float storable_bound(const Document& doc) {
    const double limit = doc.packed && doc.quant_step > 0 ? kCpMaxAbs * doc.quant_step : INFINITY;
    return std::isfinite(limit) ? float(limit) : std::numeric_limits<float>::max();
}

// Control points must stay storable: finite, and for a packed container within the coders'
// range (+-kCpMaxAbs quantization steps). Checked after each geometric operation, so that the
// error names it rather than the container write that would fail later (or not at all, with
// only --render).
void check_storable(const Document& doc, const Channel& ch, const Script& script, const Operation& op) {
    const float bound = storable_bound(doc);
    const Splines& s = ch.splines;
    for (const std::vector<float>* values : {&s.x, &s.y, &s.r}) {
        bool ok = true;
        for (const float v : *values) ok &= std::fabs(v) <= bound;
        if (ok) continue;
        const float v = *std::find_if(values->begin(), values->end(), [&](float u) { return !(std::fabs(u) <= bound); });
        char text[160];
        std::snprintf(text, sizeof text, "a control point of channel %s ends up at %g, %s", ch.name.c_str(), double(v),
                      std::isfinite(v) ? ("beyond the +-" + std::to_string(std::lround(bound)) + " px a container can store").c_str()
                                       : "which is not a finite number");
        bad(script, op, text);
    }
}

// Builds a Splines array node by node (the structural edits rebuild rather than splice).
struct SplineBuilder {
    Splines out;
    // Room for `like` plus the given extra control points and splines, so that the rebuild
    // never grows (reallocates and copies) its arrays.
    explicit SplineBuilder(const Splines& like, std::size_t extra_points = 0, std::size_t extra_splines = 0) {
        const std::size_t points = like.x.size() + extra_points, splines = like.degree.size() + extra_splines;
        out.x.reserve(points);
        out.y.reserve(points);
        out.r.reserve(points);
        out.degree.reserve(splines);
        out.spline_cp_offset.reserve(splines + 1);
        out.node_spline_offset.reserve(like.node_spline_offset.size());
        out.node_spline_offset = {0};
        out.spline_cp_offset = {0};
    }
    SplineBuilder() : SplineBuilder(Splines{}) {}
    void add_point(float x, float y, float r) {
        out.x.push_back(x);
        out.y.push_back(y);
        out.r.push_back(r);
    }
    // Closes a spline made of the points added since the last one; degree clamped to n - 1
    // (a clamped B-spline needs n > p). A spline without points is dropped.
    void end_spline(int degree) {
        const std::uint32_t first = out.spline_cp_offset.back();
        const std::uint32_t count = std::uint32_t(out.x.size()) - first;
        if (count == 0) return;
        out.degree.push_back(std::uint8_t(std::min<std::uint32_t>(std::uint32_t(degree), count - 1)));
        out.spline_cp_offset.push_back(std::uint32_t(out.x.size()));
    }
    void copy_spline(const Splines& s, std::uint32_t k, float dx = 0, float dy = 0) {
        for (std::uint32_t i = s.spline_cp_offset[k]; i < s.spline_cp_offset[k + 1]; ++i) add_point(s.x[i] + dx, s.y[i] + dy, s.r[i]);
        end_spline(s.degree[k]);
    }
    void end_node() { out.node_spline_offset.push_back(std::uint32_t(out.degree.size())); }
};

// The splines again, node by node: spline k unless drop[k], then its copy offset by (dx, dy)
// if copy[k]. Empty splines are dropped and degrees clamped below the point count, as
// SplineBuilder does. Sizes are counted first, so every array is allocated once.
Splines rebuild_splines(const Splines& s, std::size_t nodes, const Mask& drop, const Mask& copy, float dx, float dy) {
    std::size_t points = 0, splines = 0;
    for (std::size_t k = 0; k < s.degree.size(); ++k) {
        const std::size_t n = s.spline_cp_offset[k + 1] - s.spline_cp_offset[k];
        const std::size_t copies = n == 0 ? 0 : std::size_t(drop[k] == 0) + std::size_t(copy[k] != 0);
        points += copies * n;
        splines += copies;
    }
    Splines out;
    out.x.resize(points);
    out.y.resize(points);
    out.r.resize(points);
    out.degree.resize(splines);
    out.spline_cp_offset.resize(splines + 1);
    out.node_spline_offset.resize(nodes + 1);
    // Output control points come in runs that are contiguous in the input (kept splines between
    // two changes): each run is one block copy.
    std::size_t c = 0, m = 0, run_from = 0, run_at = 0;
    auto flush = [&] {
        for (auto [from, to] : {std::pair{&s.x, &out.x}, {&s.y, &out.y}, {&s.r, &out.r}})
            std::copy_n(from->begin() + std::ptrdiff_t(run_from), c - run_at, to->begin() + std::ptrdiff_t(run_at));
    };
    auto put = [&](std::size_t k, bool shifted) {
        const std::uint32_t a = s.spline_cp_offset[k], b = s.spline_cp_offset[k + 1];
        if (shifted || a != run_from + (c - run_at)) {  // the run breaks here
            flush();
            run_from = a;
            run_at = c;
        }
        c += b - a;
        out.degree[m] = std::uint8_t(std::min<std::uint32_t>(s.degree[k], b - a - 1));
        out.spline_cp_offset[++m] = std::uint32_t(c);
        if (shifted) {
            flush();
            for (std::size_t i = run_at; i < c; ++i) {
                out.x[i] += dx;
                out.y[i] += dy;
            }
            run_from = b;
            run_at = c;
        }
    };
    for (std::size_t n = 0; n < nodes; ++n) {
        for (std::uint32_t k = s.node_spline_offset[n]; k < s.node_spline_offset[n + 1]; ++k) {
            if (s.spline_cp_offset[k + 1] == s.spline_cp_offset[k]) continue;
            if (drop[k] == 0) put(k, false);
            if (copy[k] != 0) put(k, true);
        }
        out.node_spline_offset[n + 1] = std::uint32_t(m);
    }
    flush();
    return out;
}

// Per control point: 1 when its node is selected and it lies in the region.
Mask point_mask(const Channel& ch, const Mask& nodes, const Region& region) {
    const Splines& s = ch.splines;
    Mask m(s.x.size(), 0);
    // Raw pointers: a byte store may alias anything, so through the vectors every iteration
    // would reload their data pointers.
    const float* xs = s.x.data();
    const float* ys = s.y.data();
    std::uint8_t* out = m.data();
    for (std::uint32_t n = 0; n < ch.tree.size(); ++n) {
        if (!nodes[n]) continue;
        const std::uint32_t end = s.spline_cp_offset[s.node_spline_offset[n + 1]];
        for (std::uint32_t i = s.spline_cp_offset[s.node_spline_offset[n]]; i < end; ++i)
            out[i] = region.contains(xs[i], ys[i]);
    }
    return m;
}

// Per spline: 1 when any of its control points is selected.
Mask spline_mask(const Splines& s, const Mask& points) {
    Mask m(s.degree.size(), 0);
    const std::uint32_t* cp = s.spline_cp_offset.data();
    const std::uint8_t* in = points.data();
    std::uint8_t* out = m.data();
    for (std::size_t k = 0; k < m.size(); ++k) {
        std::uint8_t any = 0;
        for (std::uint32_t i = cp[k]; i < cp[k + 1]; ++i) any |= in[i];
        out[k] = any;
    }
    return m;
}

std::size_t count(const Mask& m) { return std::size_t(std::count(m.begin(), m.end(), std::uint8_t{1})); }

std::vector<Channel*> target_channels(Document& doc, const Script& script, const Operation& op) {
    std::vector<Channel*> out;
    if (op.channels.empty()) {
        for (auto& c : doc.channels) out.push_back(&c);
        return out;
    }
    for (const std::string& name : op.channels) {
        auto it = std::find_if(doc.channels.begin(), doc.channels.end(), [&](const Channel& c) { return c.name == name; });
        if (it == doc.channels.end()) {
            std::string names;
            for (const auto& c : doc.channels) names += (names.empty() ? "" : ", ") + c.name;
            bad(script, op, "no channel '" + name + "' (this container has " + names + ")");
        }
        if (std::find(out.begin(), out.end(), &*it) == out.end()) out.push_back(&*it);
    }
    return out;
}

void set_removed(Channel& ch, std::uint32_t n, bool removed) {
    if (ch.removed.empty()) {
        if (!removed) return;
        ch.removed.assign(ch.tree.size(), 0);
    }
    if (n != 0) ch.removed[n] = removed;  // the root is the background: never removed
}

struct Touched {
    std::size_t points = 0, splines = 0;
    bool storable = true;  // every moved point within storable_bound
};

// Moves the control points of `points` in place by f(x, y, r), radii clamped at 0; counts them
// and their splines (the spline index advances with the point index: one pass).
template <class F>
Touched transform_points(Channel& ch, const Mask& points, float bound, F&& f) {
    Splines& s = ch.splines;
    const std::uint32_t* cp = s.spline_cp_offset.data();
    Touched out;
    std::size_t k = 0, counted = std::size_t(-1);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!points[i]) continue;
        double x = s.x[i], y = s.y[i], r = s.r[i];
        f(x, y, r);
        s.x[i] = float(x);
        s.y[i] = float(y);
        s.r[i] = float(std::max(0.0, r));
        out.storable &= std::fabs(s.x[i]) <= bound && std::fabs(s.y[i]) <= bound && s.r[i] <= bound;
        ++out.points;
        while (cp[k + 1] <= i) ++k;
        if (k != counted) {
            ++out.splines;
            counted = k;
        }
    }
    return out;
}

// Inserts (x, y) into the control polygon segment of a touched spline nearest to it.
std::size_t insert_point(Channel& ch, const Mask& splines, const Operation& op) {
    const Splines& s = ch.splines;
    double best = std::numeric_limits<double>::infinity(), best_t = 0;
    long long best_spline = -1;
    std::uint32_t best_after = 0;
    for (std::uint32_t k = 0; k < s.degree.size(); ++k) {
        if (!splines[k]) continue;
        const std::uint32_t a = s.spline_cp_offset[k], b = s.spline_cp_offset[k + 1];
        for (std::uint32_t i = a; i < b; ++i) {
            const std::uint32_t j = i + 1 < b ? i + 1 : i;
            const double ex = s.x[j] - s.x[i], ey = s.y[j] - s.y[i], len2 = ex * ex + ey * ey;
            const double t = len2 > 0 ? std::clamp(((op.at_x - s.x[i]) * ex + (op.at_y - s.y[i]) * ey) / len2, 0.0, 1.0) : 0.0;
            const double px = s.x[i] + t * ex - op.at_x, py = s.y[i] + t * ey - op.at_y, d = px * px + py * py;
            if (d < best) best = d, best_spline = k, best_after = i, best_t = t;
            if (j == i) break;
        }
    }
    if (best_spline < 0) return 0;
    const std::uint32_t j = std::min(best_after + 1, s.spline_cp_offset[std::size_t(best_spline) + 1] - 1);
    const float r = op.has_radius ? float(op.radius) : float(s.r[best_after] + best_t * (s.r[j] - s.r[best_after]));
    Splines& m = ch.splines;
    const auto at = std::ptrdiff_t(best_after + 1);
    m.x.insert(m.x.begin() + at, float(op.at_x));
    m.y.insert(m.y.begin() + at, float(op.at_y));
    m.r.insert(m.r.begin() + at, r);
    for (std::size_t k = std::size_t(best_spline) + 1; k < m.spline_cp_offset.size(); ++k) ++m.spline_cp_offset[k];
    return 1;
}

// A copy of `source`'s selected nodes (and their touched splines, offset) appended as new
// nodes under `into`; a copied node whose parent is copied too keeps that parent.
std::size_t paste_nodes(const Document& target_doc, Channel& ch, const Document& source_doc, const Channel& src,
                        const Mask& nodes, const Mask& splines, std::uint32_t into, const Operation& op,
                        std::size_t& splines_added, std::size_t& points_added) {
    NodeArrays& t = ch.tree;
    const NodeArrays& st = src.tree;
    const std::size_t first_new = t.size();
    std::vector<std::uint32_t> mapped(st.size(), 0xFFFFFFFFu);
    SplineBuilder builder;
    builder.out = ch.splines;
    const int level_scale = target_doc.bit_depth == source_doc.bit_depth ? 0 : (target_doc.bit_depth > source_doc.bit_depth ? 1 : -1);
    const bool in_region = op.region.kind != RegionKind::Everywhere;
    for (std::uint32_t n = 0; n < st.size(); ++n) {
        if (!nodes[n]) continue;
        // A region pastes what it touches: a node none of whose splines it touches is left out.
        if (in_region && std::none_of(splines.begin() + src.splines.node_spline_offset[n],
                                      splines.begin() + src.splines.node_spline_offset[n + 1], [](std::uint8_t v) { return v != 0; }))
            continue;
        const std::uint32_t parent = n != 0 && mapped[st.parent[n]] != 0xFFFFFFFFu ? mapped[st.parent[n]] : into;
        const std::uint32_t id = std::uint32_t(t.size());
        mapped[n] = id;
        int level = st.level[n];
        if (level_scale > 0) level *= 257;
        if (level_scale < 0) level = (level + 128) / 257;
        t.parent.push_back(parent);
        t.level.push_back(std::uint16_t(level));
        t.area.push_back(st.area[n]);
        t.perimeter.push_back(st.perimeter[n]);
        t.depth.push_back(t.depth[parent] + 1);
        auto shift = [](std::uint32_t v, double d, std::uint32_t limit) {
            return std::uint32_t(std::clamp(std::lround(double(v) + d), 0l, long(limit)));
        };
        t.x0.push_back(shift(st.x0[n], op.dx, target_doc.width));
        t.x1.push_back(shift(st.x1[n], op.dx, target_doc.width));
        t.y0.push_back(shift(st.y0[n], op.dy, target_doc.height));
        t.y1.push_back(shift(st.y1[n], op.dy, target_doc.height));
        if (!ch.removed.empty()) ch.removed.push_back(0);
        // A node removed in the source stays removed here (restore brings it back).
        if (!src.removed.empty() && src.removed[n] != 0) set_removed(ch, id, true);
        for (std::uint32_t k = src.splines.node_spline_offset[n]; k < src.splines.node_spline_offset[n + 1]; ++k)
            if (splines[k]) {
                builder.copy_spline(src.splines, k, float(op.dx), float(op.dy));
                ++splines_added;
                points_added += src.splines.spline_cp_offset[k + 1] - src.splines.spline_cp_offset[k];
            }
        builder.end_node();
        // Pasted nodes come without skeletons (their splines are the geometry).
        if (ch.has_skeletons) ch.skeletons.node_branch_offset.push_back(ch.skeletons.node_branch_offset.back());
    }
    ch.splines = std::move(builder.out);
    build_children(t);
    return t.size() - first_new;
}

}  // namespace

std::vector<OperationReport> apply_script(Document& doc, const Script& script, SourceCache& sources) {
    std::vector<OperationReport> reports;
    const int max_level = doc.bit_depth == 16 ? 65535 : 255;
    for (const Operation& op : script.operations) {
        OperationReport report;
        report.name = op.name;
        const bool geometric = op.kind >= OpKind::DeletePoints;
        const std::vector<Channel*> channels = target_channels(doc, script, op);

        const Document* source_doc = nullptr;
        if (op.kind == OpKind::Paste) {
            auto it = sources.documents.find(op.source);
            if (it == sources.documents.end()) {
                try {
                    it = sources.documents.emplace(op.source, read_container(op.source)).first;
                } catch (const Error& e) {
                    bad(script, op, std::string("cannot paste from it: ") + e.what());
                }
            }
            source_doc = &it->second;
        }

        for (Channel* chp : channels) {
            Channel& ch = *chp;
            const Channel* src = &ch;
            if (source_doc) {
                auto it = std::find_if(source_doc->channels.begin(), source_doc->channels.end(),
                                       [&](const Channel& c) { return c.name == ch.name; });
                if (it == source_doc->channels.end())
                    bad(script, op, op.source + " has no channel '" + ch.name + "' (narrow the paste with \"channels\")");
                if (!it->has_splines) bad(script, op, op.source + ": channel " + ch.name + " has no splines");
                src = &*it;
            }
            if (geometric && !ch.has_splines)
                bad(script, op, "channel " + ch.name + " has no splines: encode the image (or fit-splines) first");

            const Mask nodes = select_nodes(source_doc ? *source_doc : doc, *src, op.nodes, script.file);
            const std::size_t selected = count(nodes);
            report.nodes_selected += selected;
            const NodeArrays& t = ch.tree;
            const std::size_t points_before = report.points_touched, splines_before = report.splines_touched,
                              added_before = report.nodes_added;
            // Moves the selected nodes' points in the region by f, counting them and their splines.
            bool checked = false;  // storability settled by the transform itself
            auto touch = [&](auto&& f) {
                const Touched moved = transform_points(ch, point_mask(ch, nodes, op.region), storable_bound(doc), f);
                report.points_touched += moved.points;
                report.splines_touched += moved.splines;
                if (!moved.storable) check_storable(doc, ch, script, op);  // names the point
                checked = true;
            };

            switch (op.kind) {
                case OpKind::Remove:
                    for (std::uint32_t n = 1; n < t.size(); ++n)
                        if (nodes[n]) set_removed(ch, n, true);
                    break;
                case OpKind::Restore:
                    for (std::uint32_t n = 1; n < t.size(); ++n)
                        if (nodes[n]) set_removed(ch, n, false);
                    break;
                case OpKind::RemoveSubtree: {
                    Mask sub = nodes;
                    for (std::size_t n = 1; n < t.size(); ++n) sub[n] |= sub[t.parent[n]];
                    for (std::uint32_t n = 1; n < t.size(); ++n)
                        if (sub[n]) set_removed(ch, n, true);
                    break;
                }
                case OpKind::Keep: {
                    Mask keep = nodes;
                    if (op.with_ancestors)
                        for (std::size_t n = t.size(); n-- > 1;) keep[t.parent[n]] |= keep[n];
                    for (std::uint32_t n = 1; n < t.size(); ++n)
                        if (!keep[n]) set_removed(ch, n, true);
                    break;
                }
                case OpKind::SetLevel:
                    for (std::size_t n = 0; n < t.size(); ++n)
                        if (nodes[n])
                            ch.tree.level[n] = std::uint16_t(std::clamp(op.has_level ? op.level : int(t.level[n]) + op.shift, 0, max_level));
                    break;
                case OpKind::DeletePoints: {
                    const Mask points = point_mask(ch, nodes, op.region);
                    const Splines& s = ch.splines;
                    SplineBuilder b(s);
                    for (std::uint32_t n = 0; n < t.size(); ++n) {
                        for (std::uint32_t k = s.node_spline_offset[n]; k < s.node_spline_offset[n + 1]; ++k) {
                            bool changed = false;
                            for (std::uint32_t i = s.spline_cp_offset[k]; i < s.spline_cp_offset[k + 1]; ++i) {
                                if (points[i]) changed = true;
                                else b.add_point(s.x[i], s.y[i], s.r[i]);
                            }
                            b.end_spline(s.degree[k]);
                            report.splines_touched += changed;
                        }
                        b.end_node();
                    }
                    report.points_touched += count(points);
                    ch.splines = std::move(b.out);
                    break;
                }
                case OpKind::Translate:
                    touch([&](double& x, double& y, double&) {
                        x += op.dx;
                        y += op.dy;
                    });
                    break;
                case OpKind::Rotate: {
                    // Reduced in degrees first: 1e300 degrees is a whole number of turns.
                    const double a = std::fmod(op.degrees, 360.0) * std::numbers::pi / 180.0, c = std::cos(a), sn = std::sin(a);
                    // Image coordinates (y down): positive degrees turn clockwise on screen.
                    touch([&](double& x, double& y, double&) {
                        const double u = x - op.cx, v = y - op.cy;
                        x = op.cx + c * u - sn * v;
                        y = op.cy + sn * u + c * v;
                    });
                    break;
                }
                case OpKind::Scale: {
                    const double radius_factor = op.scale_radii ? std::sqrt(std::fabs(op.sx * op.sy)) : 1.0;
                    touch([&](double& x, double& y, double& r) {
                        x = op.cx + op.sx * (x - op.cx);
                        y = op.cy + op.sy * (y - op.cy);
                        r *= radius_factor;
                    });
                    break;
                }
                case OpKind::ScaleRadii:
                    touch([&](double&, double&, double& r) { r *= op.factor; });
                    break;
                case OpKind::OffsetRadii:
                    touch([&](double&, double&, double& r) { r += op.offset; });
                    break;
                case OpKind::SetDegree: {
                    const Mask splines = spline_mask(ch.splines, point_mask(ch, nodes, op.region));
                    Splines& s = ch.splines;
                    for (std::size_t k = 0; k < splines.size(); ++k)
                        if (splines[k]) {
                            s.degree[k] = std::uint8_t(std::min<std::uint32_t>(std::uint32_t(op.degree), s.spline_cp_offset[k + 1] - s.spline_cp_offset[k] - 1));
                            ++report.splines_touched;
                        }
                    break;
                }
                case OpKind::InsertPoint: {
                    const Mask splines = spline_mask(ch.splines, point_mask(ch, nodes, op.region));
                    const std::size_t inserted = insert_point(ch, splines, op);
                    report.points_touched += inserted;
                    report.splines_touched += inserted;
                    break;
                }
                case OpKind::AddSpline: {
                    const Splines& s = ch.splines;
                    SplineBuilder b(s, selected * op.points.size(), selected);
                    for (std::uint32_t n = 0; n < t.size(); ++n) {
                        for (std::uint32_t k = s.node_spline_offset[n]; k < s.node_spline_offset[n + 1]; ++k) b.copy_spline(s, k);
                        if (nodes[n]) {
                            for (const ControlPoint& p : op.points) b.add_point(p.x, p.y, p.r);
                            b.end_spline(op.degree);
                            ++report.splines_touched;
                            report.points_touched += op.points.size();
                        }
                        b.end_node();
                    }
                    ch.splines = std::move(b.out);
                    break;
                }
                case OpKind::DeleteSplines:
                case OpKind::Copy: {
                    const Mask splines = spline_mask(ch.splines, point_mask(ch, nodes, op.region));
                    const Splines& s = ch.splines;
                    report.splines_touched += count(splines);
                    for (std::size_t k = 0; k < splines.size(); ++k)
                        if (splines[k]) report.points_touched += s.spline_cp_offset[k + 1] - s.spline_cp_offset[k];
                    const Mask none(splines.size(), 0);
                    if (op.kind == OpKind::DeleteSplines)
                        ch.splines = rebuild_splines(s, t.size(), splines, none, 0.f, 0.f);
                    else
                        ch.splines = rebuild_splines(s, t.size(), op.cut ? splines : none, splines, float(op.dx), float(op.dy));
                    break;
                }
                case OpKind::Perturb: {
                    const PerturbSpec& q = op.perturb;
                    PerturbParams params;
                    params.displacement = {q.displacement[0], q.displacement[1]};
                    params.radius_scale = {q.radius_scale[0], q.radius_scale[1]};
                    params.rotation = {q.rotation[0], q.rotation[1]};
                    params.scale = {q.scale[0], q.scale[1]};
                    params.sigma_factor = q.sigma_factor;
                    params.clamp = q.clamp;
                    params.centre = PerturbCentre(q.centre);
                    params.coherence_px = q.coherence_px;
                    perturb_splines(ch.splines, t.size(), nodes, params, q.seed, int(doc.width), int(doc.height));
                    const Splines& s = ch.splines;
                    for (std::uint32_t n = 0; n < t.size(); ++n)
                        if (nodes[n]) {
                            report.splines_touched += s.node_spline_offset[n + 1] - s.node_spline_offset[n];
                            report.points_touched += s.spline_cp_offset[s.node_spline_offset[n + 1]] - s.spline_cp_offset[s.node_spline_offset[n]];
                        }
                    break;
                }
                case OpKind::Paste: {
                    const Mask splines = spline_mask(src->splines, point_mask(*src, nodes, op.region));
                    std::uint32_t into = 0;
                    if (op.has_into) {
                        const Mask targets = select_nodes(doc, ch, op.into, script.file);
                        if (count(targets) != 1)
                            bad(script, op, "\"into\" selects " + std::to_string(count(targets)) + " nodes in channel " + ch.name +
                                                "; it must select exactly one");
                        into = std::uint32_t(std::find(targets.begin(), targets.end(), 1) - targets.begin());
                    }
                    report.nodes_added += paste_nodes(doc, ch, *source_doc, *src, nodes, splines, into, op,
                                                      report.splines_touched, report.points_touched);
                    break;
                }
            }
            // The pixel map no longer describes shapes that moved; an operation that touched
            // nothing keeps it (a lossless container stays lossless).
            if (geometric && (report.points_touched != points_before || report.splines_touched != splines_before ||
                              report.nodes_added != added_before)) {
                ch.pixel_node.clear();
                // Operations that create or move points other than through touch(): copy,
                // paste, add_spline, insert_point, perturb (deleting or re-degreeing moves none).
                if (!checked && op.kind != OpKind::DeletePoints && op.kind != OpKind::DeleteSplines &&
                    op.kind != OpKind::SetDegree)
                    check_storable(doc, ch, script, op);
            }
        }
        if (op.require_nonempty && report.nodes_selected == 0)
            bad(script, op, "the node selection is empty (add \"allow_empty\": true if that is expected)");
        reports.push_back(report);
    }
    doc.lossless = !doc.channels.empty() && std::all_of(doc.channels.begin(), doc.channels.end(), [&](const Channel& c) {
        return c.pixel_node.size() == std::size_t(doc.width) * doc.height;
    });
    doc.edits.push_back(script.canonical);
    // Control points moved off the storage grid would render here otherwise than the written file.
    snap_control_points(doc);
    return reports;
}

}  // namespace spt::edit

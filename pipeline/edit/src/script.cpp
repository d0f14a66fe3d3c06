// Edit-script reader: JSON -> Script, with one-line errors that name the file and JSON path.
#include <cmath>
#include <filesystem>
#include <set>

#include "spt/augment.hpp"
#include "spt/container.hpp"
#include "spt/edit_script.hpp"
#include "spt/errors.hpp"
#include "spt/json_read.hpp"

namespace spt::edit {
namespace {

using nlohmann::json;

// A JSON value with its path; every accessor fails with "FILE: PATH: message".
struct Node {
    const json& value;
    std::string path;
    const std::string& file;

    [[noreturn]] void bad(const std::string& message) const { fail(kExitData, file + ": " + path + ": " + message); }

    Node at(const std::string& key) const { return Node{value.at(key), path + "." + key, file}; }
    Node at(std::size_t i) const { return Node{value.at(i), path + "[" + std::to_string(i) + "]", file}; }
    bool has(const std::string& key) const { return value.contains(key); }

    const json& object() const {
        if (!value.is_object()) bad("expected an object");
        return value;
    }
    // Rejects keys outside `allowed`, so a typo never passes silently.
    void only_keys(const std::vector<const char*>& allowed) const {
        for (const auto& item : object().items()) {
            bool known = false;
            for (const char* key : allowed) known |= item.key() == key;
            if (!known) bad("unknown key '" + item.key() + "'");
        }
    }
    double number() const {
        if (!value.is_number()) bad("expected a number");
        const double v = value.get<double>();
        if (!std::isfinite(v)) bad("expected a finite number");
        return v;
    }
    long long integer(long long lo, long long hi) const {
        // JSON Schema counts 1.0 as an integer (and Python's json writes floats that way).
        if (value.is_number_float()) {
            const double d = value.get<double>();
            if (!(d == std::floor(d)) || !(d >= double(lo) && d <= double(hi)))
                bad("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
            return static_cast<long long>(d);
        }
        if (!value.is_number_integer() && !value.is_number_unsigned()) bad("expected an integer");
        const long long v = value.is_number_unsigned() ? static_cast<long long>(std::min<std::uint64_t>(value.get<std::uint64_t>(), std::uint64_t(hi) + 1))
                                                       : value.get<long long>();
        if (v < lo || v > hi) bad("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return v;
    }
    bool boolean() const {
        if (!value.is_boolean()) bad("expected true or false");
        return value.get<bool>();
    }
    std::string string() const {
        if (!value.is_string()) bad("expected a string");
        return value.get<std::string>();
    }
    std::size_t array(std::size_t min_size, std::size_t max_size = std::size_t(-1)) const {
        if (!value.is_array()) bad("expected an array");
        if (value.size() < min_size || value.size() > max_size)
            bad(min_size == max_size ? "expected " + std::to_string(min_size) + " items"
                                     : "expected at least " + std::to_string(min_size) + " items");
        return value.size();
    }
    // [a, b] of numbers.
    std::pair<double, double> pair() const {
        array(2, 2);
        return {at(0).number(), at(1).number()};
    }
};

// [lo, hi] with null for an open end.
Range parse_range(const Node& n) {
    n.array(2, 2);
    Range r;
    if (!n.value[0].is_null()) r.lo = n.at(0).number();
    if (!n.value[1].is_null()) r.hi = n.at(1).number();
    if (r.lo > r.hi) n.bad("empty range (lo > hi)");
    return r;
}

Attribute parse_attribute(const Node& n, const std::string& key) {
    static const std::pair<const char*, Attribute> names[] = {
        {"area", Attribute::Area}, {"area_fraction", Attribute::AreaFraction}, {"perimeter", Attribute::Perimeter},
        {"circularity", Attribute::Circularity}, {"complexity", Attribute::Complexity}, {"level", Attribute::Level},
        {"depth", Attribute::Depth}};
    for (const auto& [name, a] : names)
        if (key == name) return a;
    n.bad("unknown attribute '" + key + "' (area, area_fraction, perimeter, circularity, complexity, level, depth)");
}

Selector parse_selector(const Node& n) {
    Selector s;
    s.path = n.path;
    if (n.value.is_string()) {
        if (n.string() != "all") n.bad("unknown selector '" + n.string() + "' (the only named selector is \"all\")");
        return s;
    }
    const json& o = n.object();
    if (o.empty()) n.bad("empty selector");
    // The selector's kind is its one key that names a kind (modifiers such as "at_level" and
    // "include_self" go beside it).
    static const char* const kinds[] = {"ids", "pixel", "descendants", "ancestors", "levels", "where",
                                        "layers", "inside", "union", "intersect", "minus", "all"};
    std::string key;
    for (const char* k : kinds)
        if (o.contains(k)) {
            if (!key.empty()) n.bad("give one of '" + key + "' or '" + k + "', not both");
            key = k;
        }
    if (key.empty()) key = o.begin().key();
    auto operands = [&](const char* name, std::size_t min, std::size_t max) {
        const Node list = n.at(name);
        const std::size_t count = list.array(min, max);
        for (std::size_t i = 0; i < count; ++i) s.operands.push_back(parse_selector(list.at(i)));
    };
    if (key == "ids") {
        s.kind = SelectorKind::Ids;
        n.only_keys({"ids"});
        const Node list = n.at("ids");
        const std::size_t count = list.array(1);
        for (std::size_t i = 0; i < count; ++i) s.ids.push_back(std::uint32_t(list.at(i).integer(0, 0xFFFFFFFFll)));
    } else if (key == "pixel") {
        s.kind = SelectorKind::Pixel;
        n.only_keys({"pixel", "at_level"});
        std::tie(s.x, s.y) = n.at("pixel").pair();
        if (n.has("at_level")) {
            s.has_at_level = true;
            s.at_level = int(n.at("at_level").integer(0, 65535));
        }
    } else if (key == "descendants" || key == "ancestors") {
        s.kind = key == "descendants" ? SelectorKind::Descendants : SelectorKind::Ancestors;
        n.only_keys({"descendants", "ancestors", "include_self"});
        s.operands.push_back(parse_selector(n.at(key)));
        if (n.has("include_self")) s.include_self = n.at("include_self").boolean();
    } else if (key == "levels") {
        s.kind = SelectorKind::Levels;
        n.only_keys({"levels"});
        s.levels = parse_range(n.at("levels"));
    } else if (key == "where") {
        s.kind = SelectorKind::Where;
        n.only_keys({"where"});
        const Node where = n.at("where");
        if (where.object().empty()) where.bad("no predicate");
        for (const auto& item : where.value.items())
            s.predicates.push_back({parse_attribute(where, item.key()), parse_range(where.at(item.key()))});
    } else if (key == "layers") {
        s.kind = SelectorKind::Layers;
        n.only_keys({"layers", "interval"});
        s.layers = int(n.at("layers").integer(1, 65535));
        if (n.has("interval")) s.interval = int(n.at("interval").integer(1, 255));
    } else if (key == "inside") {
        s.kind = SelectorKind::Inside;
        n.only_keys({"inside"});
        const Node r = n.at("inside");
        r.array(4, 4);
        for (std::size_t i = 0; i < 4; ++i) s.rect[i] = r.at(i).number();
        if (s.rect[0] > s.rect[2] || s.rect[1] > s.rect[3]) r.bad("expected [x0, y0, x1, y1] with x0 <= x1, y0 <= y1");
    } else if (key == "union") {
        s.kind = SelectorKind::Union;
        n.only_keys({"union"});
        operands("union", 1, std::size_t(-1));
    } else if (key == "intersect") {
        s.kind = SelectorKind::Intersect;
        n.only_keys({"intersect"});
        operands("intersect", 1, std::size_t(-1));
    } else if (key == "minus") {
        s.kind = SelectorKind::Minus;
        n.only_keys({"minus"});
        operands("minus", 2, 2);
    } else if (key == "all") {
        n.only_keys({"all"});
        if (!n.at("all").boolean()) n.at("all").bad("\"all\": false selects nothing; leave the selector out instead");
    } else {
        n.bad("unknown selector '" + key +
              "' (ids, pixel, descendants, ancestors, levels, where, layers, inside, union, intersect, minus, all)");
    }
    return s;
}

Region parse_region(const Node& n) {
    Region r;
    n.object();
    if (n.value.size() != 1) n.bad("a region is one of {\"rect\"}, {\"circle\"}, {\"polygon\"}");
    const std::string key = n.value.begin().key();
    const Node v = n.at(key);
    if (key == "rect") {
        r.kind = RegionKind::Rect;
        v.array(4, 4);
        r.x0 = v.at(0).number(), r.y0 = v.at(1).number(), r.x1 = v.at(2).number(), r.y1 = v.at(3).number();
        if (r.x0 > r.x1 || r.y0 > r.y1) v.bad("expected [x0, y0, x1, y1] with x0 <= x1, y0 <= y1");
    } else if (key == "circle") {
        r.kind = RegionKind::Circle;
        v.array(3, 3);
        r.cx = v.at(0).number(), r.cy = v.at(1).number(), r.radius = v.at(2).number();
        if (r.radius < 0) v.at(2).bad("negative radius");
    } else if (key == "polygon") {
        r.kind = RegionKind::Polygon;
        const std::size_t count = v.array(3);
        for (std::size_t i = 0; i < count; ++i) {
            const auto [x, y] = v.at(i).pair();
            r.px.push_back(x);
            r.py.push_back(y);
        }
    } else {
        n.bad("unknown region '" + key + "' (rect, circle, polygon)");
    }
    return r;
}

struct OpSpec {
    const char* name;
    OpKind kind;
    bool local;  // takes "region"
};
constexpr OpSpec kOps[] = {
    {"remove", OpKind::Remove, false},           {"restore", OpKind::Restore, false},
    {"remove_subtree", OpKind::RemoveSubtree, false}, {"keep", OpKind::Keep, false},
    {"set_level", OpKind::SetLevel, false},      {"delete_points", OpKind::DeletePoints, true},
    {"translate", OpKind::Translate, true},      {"rotate", OpKind::Rotate, true},
    {"scale", OpKind::Scale, true},              {"scale_radii", OpKind::ScaleRadii, true},
    {"offset_radii", OpKind::OffsetRadii, true}, {"set_degree", OpKind::SetDegree, true},
    {"insert_point", OpKind::InsertPoint, true}, {"add_spline", OpKind::AddSpline, false},
    {"delete_splines", OpKind::DeleteSplines, true}, {"copy", OpKind::Copy, true},
    {"paste", OpKind::Paste, true},              {"perturb", OpKind::Perturb, false},
};

Operation parse_operation(const Node& n, const std::filesystem::path& script_dir) {
    Operation op;
    op.path = n.path;
    n.object();
    if (!n.has("op")) n.bad("missing \"op\"");
    op.name = n.at("op").string();
    const OpSpec* spec = nullptr;
    for (const auto& s : kOps)
        if (op.name == s.name) spec = &s;
    if (!spec) {
        std::string names;
        for (const auto& s : kOps) names += std::string(names.empty() ? "" : ", ") + s.name;
        n.at("op").bad("unknown operation '" + op.name + "' (" + names + ")");
    }
    op.kind = spec->kind;

    // Keys every operation may have, plus its own.
    std::vector<const char*> allowed = {"op", "nodes", "channels", "allow_empty", "comment"};
    if (spec->local) allowed.push_back("region");
    auto need = [&](const char* key) {
        allowed.push_back(key);
        if (!n.has(key)) n.bad(std::string("operation '") + op.name + "' needs \"" + key + "\"");
        return n.at(key);
    };
    auto optional = [&](const char* key) {
        allowed.push_back(key);
        return n.has(key);
    };

    if (n.has("nodes")) op.nodes = parse_selector(n.at("nodes"));
    else op.nodes.path = n.path + ".nodes";
    if (spec->local && n.has("region")) op.region = parse_region(n.at("region"));
    if (n.has("allow_empty")) op.require_nonempty = !n.at("allow_empty").boolean();
    if (n.has("comment")) n.at("comment").string();
    if (n.has("channels")) {
        const Node list = n.at("channels");
        const std::size_t count = list.array(1);
        for (std::size_t i = 0; i < count; ++i) op.channels.push_back(list.at(i).string());
    }

    switch (op.kind) {
        case OpKind::Remove: case OpKind::Restore: case OpKind::RemoveSubtree: case OpKind::DeletePoints:
        case OpKind::DeleteSplines:
            break;
        case OpKind::Keep:
            if (optional("with_ancestors")) op.with_ancestors = n.at("with_ancestors").boolean();
            break;
        case OpKind::SetLevel: {
            const bool has_level = optional("level"), has_shift = optional("shift");
            if (has_level == has_shift) n.bad("set_level needs exactly one of \"level\" or \"shift\"");
            op.has_level = has_level;
            if (has_level) op.level = int(n.at("level").integer(0, 65535));
            else op.shift = int(n.at("shift").integer(-65535, 65535));
            break;
        }
        case OpKind::Translate:
            std::tie(op.dx, op.dy) = need("by").pair();
            break;
        case OpKind::Rotate:
            std::tie(op.cx, op.cy) = need("center").pair();
            op.degrees = need("degrees").number();
            break;
        case OpKind::Scale: {
            std::tie(op.cx, op.cy) = need("center").pair();
            const Node f = need("factor");
            if (f.value.is_array()) std::tie(op.sx, op.sy) = f.pair();
            else op.sx = op.sy = f.number();
            if (optional("scale_radii")) op.scale_radii = n.at("scale_radii").boolean();
            break;
        }
        case OpKind::ScaleRadii:
            op.factor = need("factor").number();
            if (op.factor < 0) n.at("factor").bad("negative factor");
            break;
        case OpKind::OffsetRadii:
            op.offset = need("by").number();
            break;
        case OpKind::SetDegree:
            op.degree = int(need("degree").integer(0, 3));
            break;
        case OpKind::InsertPoint:
            std::tie(op.at_x, op.at_y) = need("at").pair();
            if (optional("radius")) {
                op.has_radius = true;
                op.radius = n.at("radius").number();
                if (op.radius < 0) n.at("radius").bad("negative radius");
            }
            break;
        case OpKind::AddSpline: {
            if (!n.has("nodes")) n.bad("add_spline needs \"nodes\" (the node(s) that get the new spline)");
            const Node list = need("points");
            const std::size_t count = list.array(1);
            for (std::size_t i = 0; i < count; ++i) {
                const Node p = list.at(i);
                p.array(3, 3);
                const double r = p.at(2).number();
                if (r < 0) p.at(2).bad("negative radius");
                op.points.push_back({float(p.at(0).number()), float(p.at(1).number()), float(r)});
            }
            op.degree = optional("degree") ? int(n.at("degree").integer(0, 3)) : 3;
            if (std::size_t(op.degree) >= count) op.degree = int(count) - 1;  // clamped B-spline: n > p
            break;
        }
        case OpKind::Copy:
            std::tie(op.dx, op.dy) = need("offset").pair();
            if (optional("cut")) op.cut = n.at("cut").boolean();
            break;
        case OpKind::Perturb: {
            PerturbSpec& p = op.perturb;
            p.seed = std::uint64_t(need("seed").integer(0, (1ll << 53)));
            auto range = [&](const char* key, double* out) {
                if (!optional(key)) return;
                std::tie(out[0], out[1]) = n.at(key).pair();
                if (out[0] > out[1]) n.at(key).bad("expected [min, max] with min <= max");
            };
            range("displacement", p.displacement);
            range("radius_scale", p.radius_scale);
            if (p.radius_scale[0] < 0) n.at("radius_scale").bad("negative radius scale (radii cannot be negative)");
            range("rotation", p.rotation);
            range("scale", p.scale);
            if (optional("sigma_factor")) {
                p.sigma_factor = n.at("sigma_factor").number();
                if (p.sigma_factor < 0) n.at("sigma_factor").bad("negative deviation factor");
            }
            if (optional("clamp")) p.clamp = n.at("clamp").boolean();
            if (optional("centre")) {
                const std::string c = n.at("centre").string();
                if (c == "node") p.centre = 0;
                else if (c == "selection") p.centre = 1;
                else if (c == "image") p.centre = 2;
                else n.at("centre").bad("expected \"node\", \"selection\" or \"image\"");
            }
            if (optional("coherence")) {
                p.coherence_px = n.at("coherence").number();
                if (p.coherence_px != 0 && !(p.coherence_px >= kMinCoherencePx))
                    n.at("coherence").bad("expected 0 (off) or a length of at least 0.01 px");
            }
            if (!n.has("nodes")) {  // default: every node but the root (the paper's augmentation)
                Selector root;
                root.kind = SelectorKind::Ids;
                root.ids = {0};
                op.nodes.kind = SelectorKind::Minus;
                op.nodes.operands = {Selector{}, root};
            }
            break;
        }
        case OpKind::Paste: {
            std::tie(op.dx, op.dy) = need("offset").pair();
            std::filesystem::path source = need("from").string();
            if (source.empty()) n.at("from").bad("empty path");
            if (source.is_relative()) source = script_dir / source;
            op.source = source.lexically_normal().string();
            if (optional("into")) {
                op.into = parse_selector(n.at("into"));
                op.has_into = true;
            }
            break;
        }
    }
    n.only_keys(allowed);
    return op;
}

}  // namespace

Script parse_script(const std::string& text, const std::string& file) {
    Script script;
    script.file = file;
    json doc;
    try {
        doc = parse_json(text);
    } catch (const std::exception& e) {
        fail(kExitData, file + ": malformed JSON: " + json_error_text(e));
    }
    const Node root{doc, "$", file};
    root.object();
    root.only_keys({"splinetree_edit", "name", "description", "operations"});
    if (!root.has("splinetree_edit")) root.bad("missing \"splinetree_edit\" (the script version, 1)");
    const long long version = root.at("splinetree_edit").integer(1, 1 << 30);
    if (version > kScriptVersion)
        root.at("splinetree_edit").bad("script version " + std::to_string(version) + " is newer than this tool's (" +
                                       std::to_string(kScriptVersion) + ")");
    if (root.has("name")) script.name = root.at("name").string();
    if (root.has("description")) root.at("description").string();
    if (!root.has("operations")) root.bad("missing \"operations\"");
    const Node ops = root.at("operations");
    const std::size_t count = ops.array(1);
    const auto dir = file == "-" ? std::filesystem::current_path() : std::filesystem::path(file).parent_path();
    for (std::size_t i = 0; i < count; ++i) script.operations.push_back(parse_operation(ops.at(i), dir));
    script.canonical = doc.dump();  // nlohmann orders object keys: canonical for equal content
    return script;
}

Script read_script(const std::string& path) {
    // The container reader's file rules: '-' is stdin, a folder or a missing file is 66.
    const std::vector<std::uint8_t> bytes = read_file_bytes(path);
    return parse_script(std::string(bytes.begin(), bytes.end()), shown_path(path));
}

}  // namespace spt::edit

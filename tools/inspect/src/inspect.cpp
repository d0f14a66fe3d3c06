#include "spt/inspect.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "spt/errors.hpp"
#include "spt/json_read.hpp"

namespace spt {
namespace {

std::string version_string(const ContainerInfo& info) {
    return std::to_string(info.major) + "." + std::to_string(info.minor);
}

nlohmann::json edit_entry(const std::string& text) {
    try {
        return parse_json(text);
    } catch (const std::exception&) {
        return text;  // not JSON (or nested too deep to show as JSON): the text as it is
    }
}

std::size_t skeleton_points(const Channel& ch) { return ch.has_skeletons ? ch.skeletons.x.size() : 0; }
std::size_t spline_count(const Channel& ch) { return ch.has_splines ? ch.splines.degree.size() : 0; }
std::size_t cp_count(const Channel& ch) { return ch.has_splines ? ch.splines.x.size() : 0; }

}  // namespace

nlohmann::json inspect_summary(const Document& doc, const ContainerInfo& info) {
    nlohmann::json chunks = nlohmann::json::array();
    for (const ChunkInfo& c : info.chunks)
        chunks.push_back({{"type", c.type},
                          {"length", c.stored_length},
                          {"raw_length", c.raw_length},
                          {"compressed", (c.flags & 1) != 0},
                          {"critical", c.critical},
                          {"known", c.known}});
    nlohmann::json channels = nlohmann::json::array();
    for (const Channel& ch : doc.channels) {
        std::size_t removed = 0;
        for (std::uint8_t r : ch.removed) removed += r;
        channels.push_back({{"name", ch.name},
                            {"tree", ch.kind == TreeKind::Max ? "max" : "min"},
                            {"connectivity", ch.connectivity},
                            {"node_count", ch.tree.size()},
                            {"removed_count", removed},
                            {"pixel_map", !ch.pixel_node.empty()},
                            {"has_skeletons", ch.has_skeletons},
                            {"has_splines", ch.has_splines},
                            {"spline_count", spline_count(ch)},
                            {"control_point_count", cp_count(ch)},
                            {"skeleton_point_count", skeleton_points(ch)}});
    }
    nlohmann::json history = nlohmann::json::array();
    for (const std::string& e : doc.edits) history.push_back(edit_entry(e));
    return {{"format_version", version_string(info)},
            {"width", doc.width},
            {"height", doc.height},
            {"bit_depth", doc.bit_depth},
            {"color_model", doc.color_model},
            {"packed", doc.packed},
            {"lossless", doc.lossless},
            {"quant_step", doc.quant_step},
            {"chunks", chunks},
            {"channels", channels},
            {"meta", doc.meta},
            {"edits", {{"count", doc.edits.size()}, {"history", history}}}};
}

std::string inspect_summary_text(const Document& doc, const ContainerInfo& info) {
    std::ostringstream o;
    o << "splinetree container " << version_string(info) << ": " << doc.width << "x" << doc.height << ", "
      << int(doc.bit_depth) << "-bit " << doc.color_model << (doc.packed ? ", packed" : "")
      << (doc.lossless ? ", lossless" : "") << "\n";
    if (doc.packed) o << "quantization step: " << doc.quant_step << " px\n";
    o << "chunks:\n";
    for (const ChunkInfo& c : info.chunks) {
        o << "  " << c.type << "  " << c.stored_length << " bytes";
        if (c.flags & 1) o << " (zstd, " << c.raw_length << " raw)";
        if (!c.known) o << (c.critical ? " [unknown critical]" : " [unknown ancillary, skipped]");
        o << "\n";
    }
    o << "channels:\n";
    for (const Channel& ch : doc.channels) {
        o << "  " << ch.name << ": " << (ch.kind == TreeKind::Max ? "max" : "min") << "-tree, "
          << int(ch.connectivity) << "-connected, " << ch.tree.size() << " nodes";
        if (!ch.pixel_node.empty()) o << ", pixel map";
        if (const auto removed = std::count(ch.removed.begin(), ch.removed.end(), std::uint8_t{1}); removed > 0)
            o << ", " << removed << " removed";
        if (ch.has_skeletons) o << ", " << skeleton_points(ch) << " skeleton points";
        if (ch.has_splines) o << ", " << spline_count(ch) << " splines / " << cp_count(ch) << " control points";
        o << "\n";
    }
    o << "edits: " << doc.edits.size() << "\n";
    for (std::size_t i = 0; i < doc.edits.size(); ++i) {
        const nlohmann::json e = edit_entry(doc.edits[i]);
        o << "  " << i + 1 << ". " << (e.contains("name") && e["name"].is_string() && !e["name"].get<std::string>().empty()
                                           ? e["name"].get<std::string>() : std::string("(unnamed)"));
        if (e.contains("operations") && e["operations"].is_array()) {
            o << ":";
            for (const auto& op : e["operations"])
                if (op.is_object() && op.contains("op") && op["op"].is_string()) o << " " << op["op"].get<std::string>();
        }
        o << "\n";
    }
    return o.str();
}

std::size_t resolve_channel(const Document& doc, const std::string& channel) {
    for (std::size_t i = 0; i < doc.channels.size(); ++i)
        if (doc.channels[i].name == channel) return i;
    if (!channel.empty() && channel.find_first_not_of("0123456789") == std::string::npos && channel.size() < 10) {
        const std::size_t i = std::stoul(channel);
        if (i < doc.channels.size()) return i;
    }
    fail(kExitUsage, "no channel \"" + channel + "\" (the container has " + std::to_string(doc.channels.size()) + ")");
}

nlohmann::json inspect_node(const Document& doc, std::size_t channel, std::uint64_t node) {
    const Channel& ch = doc.channels.at(channel);
    const NodeArrays& t = ch.tree;
    if (node >= t.size()) fail(kExitUsage, "node " + std::to_string(node) + " out of range (channel " + ch.name + " has " + std::to_string(t.size()) + " nodes)");
    const std::size_t i = static_cast<std::size_t>(node);
    const double a = static_cast<double>(t.area[i]), p = static_cast<double>(t.perimeter[i]);
    nlohmann::json children = nlohmann::json::array();
    for (std::uint32_t k = t.child_offset[i]; k < t.child_offset[i + 1]; ++k) children.push_back(t.children[k]);
    nlohmann::json branches = nlohmann::json::array();
    std::uint64_t skeleton_point_count = 0, control_point_count = 0;
    if (ch.has_skeletons) {
        const Skeletons& s = ch.skeletons;
        for (std::uint32_t b = s.node_branch_offset[i]; b < s.node_branch_offset[i + 1]; ++b) {
            nlohmann::json pts = nlohmann::json::array();
            for (std::uint32_t q = s.branch_point_offset[b]; q < s.branch_point_offset[b + 1]; ++q)
                pts.push_back({s.x[q], s.y[q], s.r[q]});
            skeleton_point_count += pts.size();
            branches.push_back({{"branch", b}, {"points", pts}});
        }
    }
    nlohmann::json splines = nlohmann::json::array();
    if (ch.has_splines) {
        const Splines& s = ch.splines;
        for (std::uint32_t k = s.node_spline_offset[i]; k < s.node_spline_offset[i + 1]; ++k) {
            nlohmann::json cps = nlohmann::json::array();
            for (std::uint32_t q = s.spline_cp_offset[k]; q < s.spline_cp_offset[k + 1]; ++q)
                cps.push_back({s.x[q], s.y[q], s.r[q]});
            control_point_count += cps.size();
            splines.push_back({{"spline", k}, {"degree", s.degree[k]}, {"control_points", cps}});
        }
    }
    return {{"channel", ch.name},
            {"node", i},
            {"level", t.level[i]},
            {"area", t.area[i]},
            {"bbox", {t.x0[i], t.y0[i], t.x1[i], t.y1[i]}},
            {"perimeter", t.perimeter[i]},
            {"circularity", p > 0 ? 4.0 * std::numbers::pi * a / (p * p) : 0.0},
            {"complexity", a > 0 ? p / a : 0.0},
            {"depth", t.depth[i]},
            {"parent", t.parent[i]},
            {"children", children},
            {"removed", !ch.removed.empty() && ch.removed[i] != 0},
            {"skeleton_point_count", skeleton_point_count},
            {"control_point_count", control_point_count},
            {"branches", branches},
            {"splines", splines}};
}

std::string inspect_node_text(const Document& doc, std::size_t channel, std::uint64_t node) {
    const nlohmann::json j = inspect_node(doc, channel, node);
    std::ostringstream o;
    o << "channel " << j["channel"].get<std::string>() << ", node " << j["node"] << (j["removed"].get<bool>() ? " (removed)" : "") << "\n"
      << "  level " << j["level"] << ", area " << j["area"] << ", perimeter " << j["perimeter"] << "\n"
      << "  bbox [" << j["bbox"][0] << ", " << j["bbox"][2] << ") x [" << j["bbox"][1] << ", " << j["bbox"][3] << ")\n"
      << "  circularity " << j["circularity"].get<double>() << ", complexity " << j["complexity"].get<double>() << "\n"
      << "  depth " << j["depth"] << ", parent " << j["parent"] << ", children " << j["children"].dump() << "\n";
    o << "  " << j["branches"].size() << " skeleton branches";
    for (const auto& b : j["branches"]) o << "\n    branch " << b["branch"] << ": " << b["points"].size() << " points";
    o << "\n  " << j["splines"].size() << " splines";
    for (const auto& s : j["splines"]) o << "\n    spline " << s["spline"] << ": degree " << s["degree"] << ", control points " << s["control_points"].dump();
    o << "\n";
    return o.str();
}

}  // namespace spt

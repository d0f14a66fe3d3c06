// splinetree-locate IN.spt X Y [--json]: the chain of nodes containing pixel (X, Y), deepest
// first (the batch form of clicking on the image in the paper's tool).
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/icicle.hpp"

int main(int argc, char** argv) {
    std::string input, channel_name, source = "auto";
    std::vector<long> coords;
    bool json = false;
    return spt::run_tool(
        argc, argv, "locate",
        "Print the chain of tree nodes containing pixel (X, Y), deepest first, with level and area.\n"
        "Rule: from the pixel map when the container has one (tree output, --lossless); otherwise from the\n"
        "splines: the node the renderer paints at the pixel (of the non-removed nodes whose shape covers it,\n"
        "the one painted last: the highest id, as nodes are painted in tree order), then its ancestors.",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("input", input, "Container ('-' = stdin)")->required();
            app.add_option("pixel", coords, "X Y: column (0 = left) and row (0 = top); more X Y pairs may follow")
                ->required()->check(CLI::Range(0, 1 << 28));
            app.add_flag("--json", json, "Print JSON (one object per pixel, one per line)");
            app.add_option("--channel", channel_name, "Channel by name (Y, Cb, Cr, A, gray) or index (default: first)");
            app.add_option("--source", source, "tree (pixel map), splines, or auto (pixel map when present)")
                ->check(CLI::IsMember({"auto", "tree", "splines"}))->capture_default_str();
        },
        [&](const spt::CommonOptions& common) {
            const std::string shown = spt::shown_path(input);
            const spt::Document doc = spt::read_container(input);
            const spt::Channel& c = spt::pick_channel(doc, channel_name, input);
            const bool has_map = c.pixel_node.size() == std::size_t(doc.width) * doc.height && !c.pixel_node.empty();
            if (source == "auto") source = has_map ? "tree" : "splines";
            if (source == "tree" && !has_map)
                spt::fail(spt::kExitData, shown + ": channel " + c.name +
                                              " has no pixel map (a lossless container: tree output, or encode/pack --lossless)");
            if (source == "splines" && !c.has_splines)
                spt::fail(spt::kExitData, shown + ": channel " + c.name +
                                              (has_map ? " has no splines (--source tree uses its pixel map)"
                                                       : " has neither a pixel map nor splines"));
            if (coords.size() % 2 != 0) spt::fail(spt::kExitUsage, shown + ": pixel coordinates come in X Y pairs (see --help)");
            for (std::size_t k = 0; k < coords.size(); k += 2)
                if (std::uint64_t(coords[k]) >= doc.width || std::uint64_t(coords[k + 1]) >= doc.height)
                    spt::fail(spt::kExitUsage, shown + ": pixel (" + std::to_string(coords[k]) + ", " +
                                                   std::to_string(coords[k + 1]) + ") is outside the " +
                                                   std::to_string(doc.width) + "x" + std::to_string(doc.height) + " image");
            spt::NodeBBoxCache cache;
            if (source == "splines" && coords.size() > 2)
                cache = spt::build_bbox_cache(c.splines, c.tree.size(), int(doc.width), int(doc.height));
            for (std::size_t k = 0; k < coords.size(); k += 2) {
                const long x = coords[k], y = coords[k + 1];
                std::vector<std::uint32_t> chain;
                try {
                    chain = source == "tree" ? spt::locate_from_pixel_map(c, doc.width, doc.height, std::uint32_t(x), std::uint32_t(y))
                                             : spt::locate_from_splines(c, doc.width, doc.height, std::uint32_t(x), std::uint32_t(y), &cache.box);
                } catch (const spt::Error& e) {
                    spt::fail(e.exit_code, shown + ": " + e.what());
                }
                const auto& t = c.tree;
                const bool removed = c.removed.size() == t.size();
                const std::string src = source == "tree" ? "pixel-map" : "splines";
                if (json) {
                    nlohmann::json out;
                    out["file"] = input;
                    out["x"] = x;
                    out["y"] = y;
                    out["channel"] = c.name;
                    out["tree"] = c.kind == spt::TreeKind::Max ? "max" : "min";
                    out["source"] = src;
                    nlohmann::json nodes = nlohmann::json::array();
                    for (auto v : chain) {
                        nlohmann::json n{{"node", v}, {"level", t.level[v]}, {"area", t.area[v]}};
                        if (t.depth.size() == t.size()) n["depth"] = t.depth[v];
                        n["removed"] = removed && c.removed[v] != 0;
                        nodes.push_back(n);
                    }
                    out["chain"] = nodes;
                    std::cout << spt::json_line(out) << "\n";
                } else {
                    if (!common.quiet)
                        std::cout << shown << ": pixel (" << x << ", " << y << "), channel " << c.name << " ("
                                  << (c.kind == spt::TreeKind::Max ? "max" : "min") << "-tree), from the " << src << "\n";
                    std::cout << "node\tlevel\tarea" << (removed ? "\tremoved" : "") << "\n";
                    for (auto v : chain) {
                        std::cout << v << "\t" << t.level[v] << "\t" << t.area[v];
                        if (removed) std::cout << "\t" << (c.removed[v] ? "yes" : "no");
                        std::cout << "\n";
                    }
                }
            }
        });
}

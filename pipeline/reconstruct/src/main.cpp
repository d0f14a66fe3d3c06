// splinetree-reconstruct IN.spt -o OUT: render a container back to an image; also the linked
// views (highlighted nodes, spline and control-point overlays, one node's mask).
#include <chrono>
#include <iostream>
#include <sstream>

#include "spt/channel_option.hpp"
#include "spt/cli.hpp"
#include "spt/node_list.hpp"
#include "spt/component_tree.hpp"
#include "spt/container.hpp"
#include "spt/image_io.hpp"
#include "spt/render_image.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

}  // namespace

int main(int argc, char** argv) {
    std::string input, output, source = "auto", highlight, overlay, nodes_text, channel_name;
    long mask_node = -1;
    bool interpolate = false, raw_channels = false, timing = false;
    CLI::App* cli = nullptr;
    return spt::run_tool(
        argc, argv, "reconstruct", "Render a spline-tree container to an image (PNG, TIFF, PNM, EXR, ...)",
        [&](CLI::App& app, spt::CommonOptions&) {
            cli = &app;
            app.add_option("input", input, "Container ('-' = stdin)")->required();
            app.add_option("-o,--output", output, "Output image; the format follows the extension")->required();
            app.add_option("--source", source, "splines, tree (the stored planes exactly, from a lossless pixel map) or auto")
                ->check(CLI::IsMember({"auto", "splines", "tree"}))->capture_default_str();
            app.add_flag("--interpolate", interpolate, "Smooth gradients between consecutive levels (SDMD)");
            app.add_option("--nodes", nodes_text, "Render only these nodes, e.g. 1,5,10-20 (root is the floor)");
            app.add_option("--highlight", highlight, "Paint these nodes' shapes in red over the image");
            app.add_option("--overlay", overlay, "Draw splines or control points (colour = degree)")
                ->check(CLI::IsMember({"splines", "cps"}));
            app.add_option("--mask", mask_node, "Write one node's binary shape instead of the image (0, the root: every pixel)")
                ->check(spt::kNonNegative);
            app.add_option("--channel", channel_name, "Channel for --nodes/--highlight/--overlay/--mask (default: first)");
            app.add_flag("--raw-channels", raw_channels, "Write the stored planes (e.g. Y Cb Cr) without colour conversion");
            app.add_flag("--timing", timing, "Print phase timings (decode, render, write; ms) as JSON on stderr");
            // A mask is the image: what changes the image does not combine with it.
            for (const char* other : {"--highlight", "--overlay", "--nodes", "--interpolate", "--raw-channels"})
                app.get_option("--mask")->excludes(other);
        },
        [&](const spt::CommonOptions& common) {
            spt::refuse_output_over_input(input, output);
            const std::string shown = spt::shown_path(input);
            for (const char* list : {"--nodes", "--highlight"}) spt::refuse_empty_node_list(*cli->get_option(list), shown);
            auto start = Clock::now();
            const spt::Document doc = spt::read_container(input);
            spt::naming_file(input, [&] { spt::require_pixels(doc); });
            const double decode_ms = ms_since(start);
            if (doc.channels.empty()) spt::fail(spt::kExitData, shown + ": container has no channels");
            const int w = int(doc.width), h = int(doc.height);
            const spt::Channel& selected = spt::pick_channel(doc, channel_name, input);
            const bool all_splines = [&] {
                for (const auto& c : doc.channels)
                    if (!c.has_splines) return false;
                return true;
            }();
            if (source == "auto") source = all_splines ? "splines" : "tree";
            if (source == "tree" && (!nodes_text.empty() || interpolate))
                spt::fail(spt::kExitUsage, "--nodes and --interpolate render splines: not with --source tree");
            if (source == "splines" && !all_splines)
                spt::fail(spt::kExitData, shown + ": container has no splines: run `splinetree encode` (or fit-splines) first, "
                                                  "or use --source tree");

            start = Clock::now();
            spt::PlaneImage planes;
            std::vector<std::uint8_t> subset;
            std::vector<std::uint32_t> subset_nodes;
            if (!nodes_text.empty()) {
                subset_nodes = spt::naming_file(input, [&] { return spt::parse_node_list(nodes_text, selected.tree.size()); });
                subset.assign(selected.tree.size(), 0);
                for (auto n : subset_nodes) subset[n] = 1;
            }
            std::vector<std::uint8_t> mask;
            if (mask_node >= 0) {
                if (std::size_t(mask_node) >= selected.tree.size())
                    spt::fail(spt::kExitUsage, shown + ": --mask " + std::to_string(mask_node) + " is not a node");
                if (!selected.has_splines) spt::fail(spt::kExitData, shown + ": --mask needs splines");
                if (mask_node == 0)
                    mask.assign(std::size_t(w) * h, 1);  // the root is the whole image (the background)
                else
                    mask = spt::naming_file(input,
                                            [&] { return spt::node_mask(selected.splines, std::uint32_t(mask_node), w, h); });
            } else {
                // An image file holds at most four planes; --raw-channels writes them all.
                planes = spt::document_planes(doc, raw_channels, [&](const spt::Channel& c) {
                    if (source == "tree") {
                        if (c.pixel_node.size() != std::size_t(w) * h)
                            spt::fail(spt::kExitData, shown + ": channel " + c.name +
                                                          " has no pixel map: --source tree needs a lossless container "
                                                          "(tree output, or encode/pack with --lossless)");
                        return spt::levels_from_pixel_map(c.tree, c.pixel_node, c.removed);
                    }
                    spt::RenderOptions options;
                    options.threads = common.threads;
                    options.interpolate = interpolate;
                    if (&c == &selected) options.node_subset = subset;
                    return spt::naming_file(input, [&] { return spt::render_channel(c, w, h, options); });
                });
            }
            const double render_ms = ms_since(start);

            start = Clock::now();
            const int orientation = spt::document_orientation(doc);  // every output displays like the input
            if (mask_node >= 0) {
                std::vector<std::uint16_t> samples(mask.begin(), mask.end());
                for (auto& s : samples) s = s ? 255 : 0;
                spt::write_image(output, doc.width, doc.height, 1, 8, samples, {.orientation = orientation});
            } else if (!highlight.empty() || !overlay.empty()) {
                std::vector<std::uint8_t> rgb = spt::preview_rgb8(planes);
                if (!selected.has_splines) spt::fail(spt::kExitData, shown + ": overlays need splines");
                std::vector<std::uint32_t> chosen;
                if (!highlight.empty()) {
                    chosen = spt::naming_file(input, [&] { return spt::parse_node_list(highlight, selected.tree.size()); });
                    spt::highlight_nodes(selected.splines, chosen, w, h, rgb.data());
                }
                if (!overlay.empty()) {
                    std::vector<std::uint32_t> all;
                    if (!chosen.empty()) all = chosen;
                    else if (!subset.empty()) all = subset_nodes;
                    else for (std::uint32_t n = 1; n < selected.tree.size(); ++n) all.push_back(n);
                    if (overlay == "splines") spt::overlay_splines(selected.splines, all, w, h, rgb.data());
                    else spt::overlay_control_points(selected.splines, all, w, h, rgb.data());
                }
                spt::write_image(output, doc.width, doc.height, 3, 8, std::vector<std::uint16_t>(rgb.begin(), rgb.end()),
                                 {.orientation = orientation});
            } else if (raw_channels) {
                const int channels = int(planes.planes.size());
                std::vector<std::uint16_t> samples(std::size_t(w) * h * channels);
                for (std::size_t p = 0; p < std::size_t(w) * h; ++p)
                    for (int c = 0; c < channels; ++c) samples[p * channels + c] = planes.planes[c][p];
                spt::write_image(output, doc.width, doc.height, channels, doc.bit_depth, samples,
                                 {.orientation = orientation});
            } else {
                spt::write_document_image(output, doc, planes);
            }
            const double write_ms = ms_since(start);
            if (timing)
                std::cerr << spt::json_line({{"decode", decode_ms}, {"render", render_ms}, {"write", write_ms}}) << "\n";
        });
}

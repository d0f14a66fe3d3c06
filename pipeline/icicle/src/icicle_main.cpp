// splinetree-icicle IN.spt -o OUT.png|OUT.svg: the icicle plot of one channel's tree, optionally
// beside the rendered image with the selected nodes highlighted (the paper's linked windows).
#include <algorithm>
#include <filesystem>
#include <unistd.h>

#include "spt/cli.hpp"
#include "spt/component_tree.hpp"
#include "spt/container.hpp"
#include "spt/icicle.hpp"
#include "spt/image_io.hpp"
#include "spt/render_image.hpp"

namespace {

// The document's image as RGB8 (w*h*3): from the splines when every channel has them, else
// from the lossless pixel maps; the selected nodes of `channel` painted red.
std::vector<std::uint8_t> image_rgb(const spt::Document& doc, const spt::Channel& channel,
                                    const std::vector<std::uint32_t>& selected, int threads, const std::string& file) {
    const int w = int(doc.width), h = int(doc.height);
    if (w == 0 || h == 0)
        spt::fail(spt::kExitData, spt::shown_path(file) + ": the container's image is " + std::to_string(w) + "x" + std::to_string(h) +
                                      " pixels: --with-image has nothing to show");
    bool splines = true, maps = true;
    for (const auto& c : doc.channels) {
        splines = splines && c.has_splines;
        maps = maps && c.pixel_node.size() == std::size_t(w) * h;
    }
    if (!splines && !maps)
        spt::fail(spt::kExitData, spt::shown_path(file) + ": --with-image needs splines or a lossless pixel map in every channel");
    const spt::PlaneImage planes = spt::document_planes(doc, false, [&](const spt::Channel& c) {
        if (!splines) return spt::levels_from_pixel_map(c.tree, c.pixel_node, c.removed);
        spt::RenderOptions options;
        options.threads = threads;
        return spt::naming_file(file, [&] { return spt::render_channel(c, w, h, options); });
    });
    std::vector<std::uint8_t> rgb = spt::preview_rgb8(planes);
    if (selected.empty()) return rgb;
    if (channel.has_splines) {
        spt::highlight_nodes(channel.splines, selected, w, h, rgb.data());
    } else {
        // The selected nodes' CCs from the pixel map: pixels whose node descends from one of them.
        std::vector<std::uint8_t> mark(channel.tree.size(), 0);
        for (auto v : selected) mark[v] = 1;
        for (std::size_t i = 1; i < mark.size(); ++i) mark[i] = mark[i] | mark[channel.tree.parent[i]];
        for (std::size_t p = 0; p < std::size_t(w) * h; ++p)
            if (mark[channel.pixel_node[p]]) {
                rgb[p * 3] = 255;
                rgb[p * 3 + 1] = 0;
                rgb[p * 3 + 2] = 0;
            }
    }
    return rgb;
}

bool is_svg(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".svg";
}

std::vector<std::uint16_t> widen(const std::vector<std::uint8_t>& v) { return {v.begin(), v.end()}; }

}  // namespace

int main(int argc, char** argv) {
    std::string input, output, color_by = "area", select, channel_name;
    std::uint64_t zoom = 0;
    int width = 1024, height = 600;
    double merge_below = 1.0;
    bool with_image = false;
    return spt::run_tool(
        argc, argv, "icicle", "Draw the icicle plot of a container's tree (PNG or SVG), optionally beside the image",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("input", input, "Container ('-' = stdin)")->required();
            app.add_option("-o,--output", output, "Output picture: .svg, or an image format (.png, ...)")->required();
            app.add_option("--color-by", color_by,
                           "Base colour from: area, perimeter, circularity, complexity, level, skeleton-points, control-points")
                ->check(CLI::IsMember({"area", "perimeter", "circularity", "complexity", "level", "skeleton-points",
                                       "control-points"}))
                ->capture_default_str();
            app.add_option("--select", select, "Outline these nodes in red, e.g. 3,7,10-12 (and highlight them in the image)");
            app.add_option("--zoom", zoom, "Plot only the subtree of this node")->check(spt::kUnsigned64);
            app.add_option("--channel", channel_name, "Channel by name (Y, Cb, Cr, A, gray) or index (default: first)");
            app.add_option("--width", width, "Width of the icicle panel in pixels")->capture_default_str();
            app.add_option("--height", height, "Height of the icicle panel in pixels")->capture_default_str();
            app.add_option("--merge-below", merge_below, "Merge runs of sibling nodes narrower than this (pixels)")
                ->check(spt::kPositive)->capture_default_str();
            app.add_flag("--with-image", with_image, "Put the rendered image (selected nodes in red) left of the plot");
        },
        [&](const spt::CommonOptions& common) {
            spt::refuse_output_over_input(input, output);
            const std::string shown = spt::shown_path(input);
            const spt::Document doc = spt::read_container(input);
            const spt::Channel& channel = spt::pick_channel(doc, channel_name, input);
            spt::IcicleOptions options;
            options.width = width;
            options.height = height;
            options.color_by = spt::parse_color_by(color_by);
            options.min_item_px = merge_below;
            options.bit_depth = doc.bit_depth;
            if (channel.tree.size() == 0) spt::fail(spt::kExitData, shown + ": channel " + channel.name + " has no nodes");
            if (std::size_t(zoom) >= channel.tree.size())
                spt::fail(spt::kExitUsage, shown + ": --zoom " + std::to_string(zoom) + " is not a node (0.." +
                                               std::to_string(channel.tree.size() - 1) + ")");
            options.zoom = std::uint32_t(zoom);
            if (!select.empty()) {
                try {
                    options.selected = spt::parse_node_list(select, channel.tree.size());
                } catch (const spt::Error& e) {
                    spt::fail(e.exit_code, shown + ": --select: " + e.what());
                }
                // The plot shows only the zoomed subtree; a selection outside it would be red in
                // the image but nowhere in the plot. Parents precede children, so a walk up from
                // a node inside the subtree meets the zoomed node.
                for (std::uint32_t n : options.selected) {
                    std::uint32_t up = n;
                    while (up > options.zoom && channel.tree.parent[up] < up) up = channel.tree.parent[up];
                    if (up != options.zoom)
                        spt::fail(spt::kExitUsage, shown + ": --select: node " + std::to_string(n) +
                                                       " is outside the subtree of --zoom " + std::to_string(options.zoom));
                }
            }
            spt::IcicleScene scene;
            try {
                scene = spt::build_icicle_scene(channel, options);
            } catch (const spt::Error& e) {
                spt::fail(e.exit_code, shown + ": " + e.what());
            }
            std::vector<std::uint8_t> image;
            const int iw = int(doc.width), ih = int(doc.height);
            // The picture is as tall as the image: a very tall one would make a canvas of the
            // plot's width times its height.
            constexpr int kMaxImageSide = 65535;
            if (with_image && (ih > kMaxImageSide || iw > kMaxImageSide))
                spt::fail(spt::kExitUsage, shown + ": --with-image shows images up to " + std::to_string(kMaxImageSide) +
                                               " pixels a side; this one is " + std::to_string(iw) + "x" + std::to_string(ih));
            if (with_image) image = image_rgb(doc, channel, options.selected, common.threads, input);
            // Small images are shown enlarged (nearest neighbour, an integer factor) up to the panel's height.
            const int zoom_image = std::max(1, std::min((height - 16) / std::max(ih, 1), 4096 / std::max(iw, 1)));
            const int sw = iw * zoom_image, sh = ih * zoom_image;
            if (is_svg(output)) {
                std::string png64;
                if (with_image) {
                    // The image goes in as a PNG: written beside the output, read back, removed.
                    namespace fs = std::filesystem;
                    const fs::path target(output);
                    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
                    const std::string tmp =
                        (dir / ("." + target.filename().string() + ".image" + std::to_string(::getpid()) + ".png")).string();
                    std::error_code ec;
                    if (!fs::is_directory(dir, ec))
                        spt::fail(spt::kExitCantCreate, output + ": cannot create: directory " + dir.string() + " does not exist");
                    try {
                        spt::write_image(tmp, doc.width, doc.height, 3, 8, widen(image));
                        png64 = spt::base64_encode(spt::read_file_bytes(tmp));
                    } catch (const spt::Error& e) {
                        fs::remove(tmp, ec);
                        spt::fail(e.exit_code, output + ": cannot write its image part (" + e.what() + ")");
                    } catch (...) {
                        fs::remove(tmp, ec);
                        throw;
                    }
                    fs::remove(tmp, ec);
                }
                const std::string svg = spt::icicle_svg_document(scene, channel, png64, sw, sh);
                spt::write_file_atomic(output, std::span(reinterpret_cast<const std::uint8_t*>(svg.data()), svg.size()));
            } else {
                std::vector<std::uint8_t> panel = spt::rasterize_icicle(scene, channel);
                int W = scene.width, H = scene.height;
                if (with_image) {
                    const int offset = sw + 16;
                    W = scene.width + offset;
                    H = std::max(scene.height, sh + 16);
                    std::vector<std::uint8_t> canvas(std::size_t(W) * H * 3, 255);
                    for (int y = 0; y < sh; ++y)
                        for (int x = 0; x < sw; ++x)
                            std::copy_n(&image[(std::size_t(y / zoom_image) * iw + std::size_t(x / zoom_image)) * 3], 3,
                                        &canvas[(std::size_t(y + 8) * W + 8 + std::size_t(x)) * 3]);
                    for (int y = 0; y < scene.height; ++y)
                        std::copy_n(&panel[std::size_t(y) * scene.width * 3], std::size_t(scene.width) * 3,
                                    &canvas[(std::size_t(y) * W + offset) * 3]);
                    panel.swap(canvas);
                }
                spt::write_image(output, std::uint32_t(W), std::uint32_t(H), 3, 8, widen(panel));
            }
            if (!common.quiet)
                std::cerr << "splinetree-icicle: " << shown << ": channel " << channel.name << ", "
                          << channel.tree.size() << " nodes, " << scene.items.size() << " drawn -> " << output << "\n";
        });
}

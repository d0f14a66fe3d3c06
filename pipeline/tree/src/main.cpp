// splinetree-tree IMAGE -o OUT.spt: one component tree per channel, with attributes.
#include <filesystem>
#include <iostream>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/image_io.hpp"
#include "spt/tree_stage.hpp"

int main(int argc, char** argv) {
    std::string input, output;
    std::string kind = "max";
    spt::TreeParams params;
    spt::ImageReadOptions read_options;
    return spt::run_tool(
        argc, argv, "tree", "Build the max-tree or min-tree of every channel of an image",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("image", input, "Input image (any format OpenImageIO reads)")->required();
            app.add_option("-o,--output", output, "Output container (.spt, '-' = stdout)")->required();
            app.add_option("--tree", kind, "max (upper level sets) or min (lower level sets)")
                ->check(CLI::IsMember({"max", "min"}));
            app.add_option("--connectivity", params.connectivity, "4 or 8")->check(CLI::IsMember({4, 8}));
            app.add_option("--min-area", params.min_area, "Nodes smaller than this fraction of the image merge into their parent")
                ->check(CLI::Range(0.0, 1.0));
            app.add_option("--layers", params.layers, "Keep only L levels chosen from the cumulative histogram (0 = all)")
                ->check(CLI::NonNegativeNumber);
            app.add_option("--interval", params.interval, "Just-distinguishable interval d of the layer selection")
                ->check(CLI::PositiveNumber);
            app.add_flag("--lossless", params.lossless, "Keep the pixel-to-node map in the archival container");
            app.add_flag("--gray", read_options.to_gray, "Use only the luma of a colour image");
            app.add_option("--max-pixels", read_options.max_pixels, "Refuse images with more pixels than this");
        },
        [&](const spt::CommonOptions& common) {
            params.kind = kind == "max" ? spt::TreeKind::Max : spt::TreeKind::Min;
            const spt::PlaneImage image = spt::read_image(input, read_options);
            const spt::Document doc =
                spt::build_tree_document(image, params, std::filesystem::path(input).filename().string(),
                                         spt::file_content_hash(input), common.threads);
            spt::write_container(doc, output);
            if (!common.quiet) {
                std::cerr << "splinetree-tree: " << input << ": " << image.width << "x" << image.height << ", "
                          << doc.channels.size() << " channel(s):";
                for (const auto& c : doc.channels) std::cerr << " " << c.name << "=" << c.tree.size() << " nodes";
                std::cerr << "\n";
            }
        });
}

// splinetree-tree IMAGE -o OUT.spt: one component tree per channel, with attributes.
#include <filesystem>
#include <iostream>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/tree_options.hpp"

int main(int argc, char** argv) {
    std::string input, output;
    spt::TreeCli tree;
    return spt::run_tool(
        argc, argv, "tree", "Build the max-tree or min-tree of every channel of an image",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("image", input, "Input image (any format OpenImageIO reads)")->required();
            app.add_option("-o,--output", output, "Output container (.spt, '-' = stdout)")->required();
            spt::add_tree_options(app, tree);
        },
        [&](const spt::CommonOptions& common) {
            spt::refuse_output_over_input(input, output);
            tree.resolve();
            const spt::PlaneImage image = spt::read_image(input, tree.read);
            spt::Document doc =
                spt::build_tree_document(image, tree.params, std::filesystem::path(input).filename().string(),
                                         spt::file_content_hash(input), common.threads);
            spt::record_read_options(doc, tree.read);
            spt::write_container(doc, output, common.threads);
            if (!common.quiet) {
                std::cerr << "splinetree-tree: " << input << ": " << image.width << "x" << image.height << ",";
                for (const auto& c : doc.channels) std::cerr << " " << c.name << " " << c.tree.size() << " nodes";
                std::cerr << "\n";
            }
        });
}

// splinetree-skeletonize IN.spt -o OUT.spt: per-node medial axes (SKEL).
#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/skeletonize_options.hpp"

int main(int argc, char** argv) {
    std::string input, output;
    spt::SkeletonizeParams params;
    return spt::run_tool(
        argc, argv, "skeletonize", "Skeletonize every node's connected component into branches of (x, y, radius)",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("input", input, "Container with trees (output of `tree`; '-' = stdin)")->required();
            app.add_option("-o,--output", output, "Output container ('-' = stdout)")->required();
            spt::add_skeletonize_options(app, params);
        },
        [&](const spt::CommonOptions& common) {
            spt::transform_container(input, output, common.threads,
                                     [&](spt::Document& doc) { spt::skeletonize_document(doc, params, common.threads); });
        });
}

// splinetree-pack IN.spt -o OUT.spt: the archival container.
#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/pack_options.hpp"

int main(int argc, char** argv) {
    std::string input, output;
    spt::PackParams params;
    return spt::run_tool(
        argc, argv, "pack", "Drop intermediates, quantize control points, entropy-code: the archival container",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("input", input, "Container with splines (output of fit-splines; '-' = stdin)")->required();
            app.add_option("-o,--output", output, "Archival container ('-' = stdout)")->required();
            spt::add_pack_options(app, params, true);
        },
        [&](const spt::CommonOptions& common) {
            spt::transform_container(input, output, common.threads,
                                     [&](spt::Document& doc) { spt::pack_document(doc, params); });
        });
}

// splinetree-fit-splines IN.spt -o OUT.spt: per-branch B-splines (SPLN).
#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/fit_options.hpp"

int main(int argc, char** argv) {
    std::string input, output;
    spt::FitStageParams params;
    return spt::run_tool(
        argc, argv, "fit-splines", "Fit a clamped B-spline over (x, y, radius) to every skeleton branch",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("input", input, "Container with skeletons (output of `skeletonize`; '-' = stdin)")->required();
            app.add_option("-o,--output", output, "Output container ('-' = stdout)")->required();
            spt::add_fit_options(app, params);
        },
        [&](const spt::CommonOptions& common) {
            spt::transform_container(input, output, common.threads,
                                     [&](spt::Document& doc) { spt::fit_document(doc, params, common.threads); });
        });
}

// splinetree-encode IMAGE -o OUT.spt: the whole one-time encode in one process.
#include <chrono>
#include <iostream>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/encode_stage.hpp"
#include "spt/fit_options.hpp"
#include "spt/pack_options.hpp"
#include "spt/skeletonize_options.hpp"

int main(int argc, char** argv) {
    std::string input, output;
    bool timing = false;
    spt::EncodeParams params;
    try {
        params = spt::encode_preset(spt::preset_from_argv(argc, argv));
    } catch (const spt::Error& e) {
        std::cerr << "splinetree-encode: " << e.what() << "\n";
        return e.exit_code;
    }
    CLI::App* cli = nullptr;
    return spt::run_tool(
        argc, argv, "encode", "Encode an image: tree, skeletonize, fit-splines and pack in one process",
        [&](CLI::App& app, spt::CommonOptions&) {
            cli = &app;
            app.add_option("image", input, "Input image (any format OpenImageIO reads)")->required();
            app.add_option("-o,--output", output, "Archival container ('-' = stdout)")->required();
            app.add_option("--preset", params.preset, "paper (the paper's tool) or compact (SDMD-like, L=10)")
                ->check(CLI::IsMember({"paper", "compact"}))->capture_default_str();
            app.add_flag("--timing", timing, "Print phase timings (ms) as JSON on stderr");
            spt::add_tree_options(app, params.tree);
            spt::add_skeletonize_options(app, params.skeletonize);
            spt::add_fit_options(app, params.fit);
            spt::add_pack_options(app, params.pack, false);
        },
        [&](const spt::CommonOptions& common) {
            spt::refuse_output_over_input(input, output);
            // --lossless promises the input's samples back: the preset's filters, which merge
            // nodes, apply only when asked for on the command line.
            if (params.tree.params.lossless) {
                if (cli->get_option("--min-area")->count() == 0) params.tree.params.min_area = 0;
                if (cli->get_option("--layers")->count() == 0) params.tree.params.layers = 0;
            }
            spt::EncodeTimings t;
            const spt::Document doc = spt::encode_image(input, params, common.threads, &t);
            const auto write_start = std::chrono::steady_clock::now();
            spt::write_container(doc, output, common.threads);
            const double write_ms =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - write_start).count();
            if (timing)
                std::cerr << nlohmann::json{{"read", t.read_ms}, {"tree", t.tree_ms}, {"skeletonize", t.skeletonize_ms},
                                            {"fit", t.fit_ms}, {"pack", t.pack_ms}, {"write", write_ms}}.dump()
                          << "\n";
            if (!common.quiet) {
                std::cerr << "splinetree-encode: " << input << ":";
                for (const auto& c : doc.channels)
                    std::cerr << " " << c.name << " " << c.tree.size() << " nodes, " << c.splines.degree.size()
                              << " splines, " << c.splines.x.size() << " control points;";
                std::cerr << "\n";
            }
        });
}

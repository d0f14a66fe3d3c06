// splinetree-edit IN.spt SCRIPT.json [SCRIPT.json ...] -o OUT.spt: applies edit scripts in
// order, records each in EDIT, optionally renders the result.
#include <chrono>
#include <iostream>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/edit.hpp"
#include "spt/render_image.hpp"

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

int main(int argc, char** argv) {
    std::string input, output, render_path;
    std::vector<std::string> scripts;
    bool report = false, timing = false;
    return spt::run_tool(
        argc, argv, "edit", "Apply JSON edit scripts to a spline-tree container (docs/edit.md)",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("input", input, "Container ('-' = stdin)")->required();
            app.add_option("scripts", scripts, "Edit scripts, applied in order ('-' = stdin)")->required();
            app.add_option("-o,--output", output, "Edited container ('-' = stdout)");
            app.add_option("--render", render_path, "Also render the edited container to this image");
            app.add_flag("--report", report, "Print what each operation selected and changed (JSON lines)");
            app.add_flag("--timing", timing, "Print phase timings (read, edit, write, render; ms) as JSON on stderr");
        },
        [&](const spt::CommonOptions& common) {
            if (output.empty() && render_path.empty()) spt::fail(spt::kExitUsage, "nothing to write: give -o OUT.spt and/or --render IMAGE");
            auto start = Clock::now();
            // Every script is read and checked before the container is touched.
            std::vector<spt::edit::Script> parsed;
            for (const auto& s : scripts) parsed.push_back(spt::edit::read_script(s));
            spt::Document doc = spt::read_container(input);
            const double read_ms = ms_since(start);

            start = Clock::now();
            spt::edit::SourceCache sources;
            for (const auto& script : parsed) {
                const auto reports = spt::edit::apply_script(doc, script, sources);
                if (report)
                    for (const auto& r : reports)
                        std::cout << nlohmann::json{{"script", script.file}, {"op", r.name}, {"nodes", r.nodes_selected},
                                                    {"points", r.points_touched}, {"splines", r.splines_touched},
                                                    {"nodes_added", r.nodes_added}}.dump() << "\n";
            }
            const double edit_ms = ms_since(start);

            start = Clock::now();
            if (!output.empty()) spt::write_container(doc, output, common.threads);
            const double write_ms = ms_since(start);

            // The image write is timed apart: its first use loads the OpenImageIO module (with
            // Debian's OIIO, ~260 shared libraries: ~0.33 s on a 2-core machine).
            double render_ms = 0, image_ms = 0;
            if (!render_path.empty()) {
                start = Clock::now();
                spt::RenderOptions options;
                options.threads = common.threads;
                const spt::PlaneImage planes = spt::render_document(doc, options);
                render_ms = ms_since(start);
                start = Clock::now();
                spt::write_document_image(render_path, doc, planes);
                image_ms = ms_since(start);
            }
            if (timing)
                std::cerr << nlohmann::json{{"read", read_ms}, {"edit", edit_ms}, {"write", write_ms}, {"render", render_ms},
                                            {"write_image", image_ms}}.dump() << "\n";
        });
}

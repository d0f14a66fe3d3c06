// splinetree-edit IN.spt SCRIPT.json [SCRIPT.json ...] -o OUT.spt: applies edit scripts in
// order, records each in EDIT, optionally renders the result.
// splinetree-edit --batch LIST SCRIPT.json [...]: the same for every job of LIST, in one process.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <iostream>
#include <memory>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/edit.hpp"
#include "spt/edit_batch.hpp"
#include "spt/job_list.hpp"
#include "spt/parallel.hpp"
#include "spt/render_image.hpp"

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

nlohmann::json report_line(const spt::edit::Script& script, const spt::edit::OperationReport& r) {
    return {{"script", script.file}, {"op", r.name}, {"nodes", r.nodes_selected}, {"points", r.points_touched},
            {"splines", r.splines_touched}, {"nodes_added", r.nodes_added}};
}

// How errors name a document the scripts edited: its input and the scripts (an edit can be what
// made it unwritable or unrenderable, e.g. points moved to infinity).
std::string edited_name(const std::string& input, const std::vector<spt::edit::Script>& scripts) {
    std::string name = spt::shown_path(input) + " edited by ";
    for (std::size_t i = 0; i < scripts.size(); ++i) {
        if (i > 0) name += ", ";
        name += scripts[i].file;
    }
    return name;
}

spt::PlaneImage render(const spt::Document& doc, int threads) {
    spt::RenderOptions options;
    options.threads = threads;
    return spt::render_document(doc, options);
}

struct BatchOptions {
    int threads = 0;
    bool report = false, timing = false;
};

// A job up to its rendered image: read, edit, the container staged, the render. Returns the
// rest (stage the image, commit every file, the timing line), which the batch runs while the
// next job is read and edited. Every file is staged before any is committed, so a failure at
// any step leaves nothing at the job's paths. The steps and their arguments are the single
// run's, so the bytes are the same.
std::function<void()> start_job(const spt::edit::Job& job, const std::vector<spt::edit::Script>& scripts,
                                spt::edit::SourceCache& sources, const BatchOptions& o) {
    auto staged = std::make_shared<std::vector<spt::StagedFile>>();
    try {
        auto start = Clock::now();
        auto doc = std::make_shared<spt::Document>(spt::read_container(job.input));
        const double read_ms = ms_since(start);

        start = Clock::now();
        for (const auto& script : scripts) {
            const auto reports = spt::edit::apply_script(*doc, script, sources);
            if (o.report)
                for (const auto& r : reports) {
                    nlohmann::json line = report_line(script, r);
                    line["input"] = job.input;
                    std::cout << spt::json_line(line) << "\n";
                }
        }
        const double edit_ms = ms_since(start);

        start = Clock::now();
        if (!job.output.empty())
            staged->push_back(spt::stage_file(
                job.output, spt::naming_file(edited_name(job.input, scripts), [&] { return spt::serialize(*doc, o.threads); })));
        const double write_ms = ms_since(start);

        std::shared_ptr<const spt::PlaneImage> planes;
        double render_ms = 0;
        if (!job.image.empty()) {
            start = Clock::now();
            planes = std::make_shared<const spt::PlaneImage>(
                spt::naming_file(edited_name(job.input, scripts), [&] { return render(*doc, o.threads); }));
            render_ms = ms_since(start);
        }
        return [=, &job, &o] {
            try {
                auto start = Clock::now();
                if (planes) staged->push_back(spt::stage_document_image(job.image, *doc, *planes));
                const double image_ms = ms_since(start);
                start = Clock::now();
                spt::commit_together(*staged);
                staged->clear();
                const double commit_ms = ms_since(start);
                if (o.timing)
                    std::cerr << spt::json_line({{"input", job.input}, {"read", read_ms}, {"edit", edit_ms},
                                                {"write", write_ms + commit_ms}, {"render", render_ms},
                                                {"write_image", image_ms}}) << "\n";
            } catch (...) {
                for (const auto& f : *staged) spt::discard_staged(f);
                throw;
            }
        };
    } catch (...) {
        for (const auto& f : *staged) spt::discard_staged(f);
        throw;
    }
}

using spt::same_file;

// An output named like a script would replace the script: refused before any work.
void refuse_over_scripts(const std::vector<std::string>& scripts, std::initializer_list<std::string> outputs,
                         const std::string& where = "") {
    for (const std::string& out : outputs)
        for (const std::string& script : scripts)
            if (!out.empty() && out != "-" && script != "-" && spt::clearly_same_file(out, script))
                spt::fail(spt::kExitUsage, where + out + ": names the edit script " + script + " (it would be replaced)");
}

// The whole batch: the list and the scripts are read and checked first (a bad line is a usage
// error before any job runs); then each job runs, a failing one reported on one line while the
// rest go on. The exit code is the first failure's. With more than one thread, a job's image
// is written (one core) while the next job is read and edited (another), unless that job
// reads what this one writes.
void run_batch(const std::string& list, const std::vector<std::string>& script_paths, const spt::CommonOptions& common,
               const BatchOptions& o) {
    if ((list == "-") + std::count(script_paths.begin(), script_paths.end(), "-") > 1)
        spt::fail(spt::kExitUsage, "stdin ('-') can hold only one of the job list and the scripts");
    const std::vector<spt::edit::Job> jobs = spt::edit::read_job_list(list);
    const std::string shown = spt::shown_path(list);
    for (const auto& job : jobs) refuse_over_scripts(script_paths, {job.output, job.image}, shown + ":" + std::to_string(job.line) + ": ");
    if (jobs.empty()) spt::fail(spt::kExitNoInput, shown + ": no jobs (every line is blank or a comment)");
    std::vector<spt::edit::Script> scripts;
    for (const auto& s : script_paths) scripts.push_back(spt::edit::read_script(s));
    std::vector<std::string> paste_sources;
    for (const auto& script : scripts)
        for (const auto& op : script.operations)
            if (!op.source.empty()) paste_sources.push_back(op.source);
    const bool overlap = spt::resolve_threads(o.threads) > 1;
    // May `next` be read while `job`'s files are still being written?
    const auto independent = [&](const spt::edit::Job& job, const spt::edit::Job& next) {
        if (!overlap) return false;
        if (job.output.empty()) return true;
        if (same_file(job.output, next.input)) return false;
        return std::none_of(paste_sources.begin(), paste_sources.end(),
                            [&](const std::string& src) { return same_file(job.output, src); });
    };

    spt::edit::SourceCache sources;  // paste sources: read-only, loaded once for every job
    std::size_t failed = 0, first_line = 0;
    int first_code = 0;
    const auto report_failure = [&](const spt::edit::Job& job) {
        const spt::Failure f = spt::current_failure();
        std::cerr << spt::job_failure_line("splinetree-edit", shown, job.line, job.input, f.message);
        if (failed++ == 0) {
            first_code = f.exit_code;
            first_line = job.line;
        }
    };
    std::future<void> writing;  // the image write and commit of jobs[writing_job]
    std::size_t writing_job = 0;
    // Waits for the job being written; reports its failure, in job order.
    const auto settle = [&] {
        if (!writing.valid()) return;
        const spt::edit::Job& job = jobs[writing_job];
        try {
            writing.get();
        } catch (const std::exception&) {
            report_failure(job);
        }
        // A later job that pastes from the container just written must see the new bytes, as a
        // separate run would.
        if (!job.output.empty())
            std::erase_if(sources.documents, [&](const auto& entry) { return same_file(entry.first, job.output); });
    };
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        if (writing.valid() && !independent(jobs[writing_job], jobs[i])) settle();
        std::function<void()> rest;
        try {
            rest = start_job(jobs[i], scripts, sources, o);
        } catch (const std::exception&) {
            settle();
            report_failure(jobs[i]);
            continue;
        }
        settle();
        writing = std::async(overlap ? std::launch::async : std::launch::deferred, std::move(rest));
        writing_job = i;
    }
    settle();
    spt::finish_batch("splinetree-edit", shown, jobs.size(), failed, first_code, first_line, common.quiet);
}

}  // namespace

int main(int argc, char** argv) {
    const bool batch = spt::batch_requested(argc, argv);
    std::string input, output, render_path, list;
    std::vector<std::string> scripts;
    bool report = false, timing = false;
    return spt::run_tool(
        argc, argv, "edit", "Apply JSON edit scripts to a spline-tree container (docs/edit.md)",
        [&](CLI::App& app, spt::CommonOptions&) {
            if (batch) {
                app.add_option("scripts", scripts, "Edit scripts, applied in order to every job ('-' = stdin)")->required();
            } else {
                app.add_option("input", input, "Container ('-' = stdin)")->required();
                app.add_option("scripts", scripts, "Edit scripts, applied in order ('-' = stdin)")->required();
            }
            app.add_option("--batch", list,
                           "Run every job of LIST in one process: one job a line, INPUT<TAB>OUTPUT.spt<TAB>IMAGE "
                           "('-' = stdin); every positional argument is then a script")
                ->type_name("LIST");
            app.add_option("-o,--output", output, "Edited container ('-' = stdout)");
            app.add_option("--render", render_path, "Also render the edited container to this image");
            app.add_flag("--report", report, "Print what each operation selected and changed (JSON lines)");
            app.add_flag("--timing", timing, "Print phase timings (read, edit, write, render; ms) as JSON on stderr");
        },
        [&](const spt::CommonOptions& common) {
            if (batch) {
                if (!output.empty() || !render_path.empty())
                    spt::fail(spt::kExitUsage, "with --batch the outputs come from the list: no -o or --render");
                run_batch(list, scripts, common, BatchOptions{common.threads, report, timing});
                return;
            }
            if (output.empty() && render_path.empty()) spt::fail(spt::kExitUsage, "nothing to write: give -o OUT.spt and/or --render IMAGE");
            if ((input == "-") + std::count(scripts.begin(), scripts.end(), "-") > 1)
                spt::fail(spt::kExitUsage, "stdin ('-') can hold only one of the container and the scripts");
            if (!output.empty() && !render_path.empty() && output != "-" && spt::clearly_same_file(output, render_path))
                spt::fail(spt::kExitUsage, output + ": -o and --render name the same file");
            if (spt::edit::names_an_image(output))
                spt::fail(spt::kExitUsage, output + ": -o writes a container, not an image (render with --render IMAGE)");
            refuse_over_scripts(scripts, {output, render_path});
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
                    for (const auto& r : reports) std::cout << spt::json_line(report_line(script, r)) << "\n";
            }
            const double edit_ms = ms_since(start);

            // Both files are staged before either is committed: a failing render or image
            // write leaves no container behind either.
            std::vector<spt::StagedFile> staged;
            std::vector<std::uint8_t> to_stdout;  // -o -: written once the image is staged
            double write_ms = 0, render_ms = 0, image_ms = 0;
            try {
                start = Clock::now();
                if (!output.empty()) {
                    auto bytes = spt::naming_file(edited_name(input, parsed), [&] { return spt::serialize(doc, common.threads); });
                    if (output == "-")
                        to_stdout = std::move(bytes);
                    else
                        staged.push_back(spt::stage_file(output, bytes));
                }
                write_ms = ms_since(start);
                // The image write is timed apart: its first use loads the OpenImageIO module (with
                // Debian's OIIO, ~260 shared libraries: ~0.3 s on a 2-core machine).
                if (!render_path.empty()) {
                    start = Clock::now();
                    const spt::PlaneImage planes =
                        spt::naming_file(edited_name(input, parsed), [&] { return render(doc, common.threads); });
                    render_ms = ms_since(start);
                    start = Clock::now();
                    staged.push_back(spt::stage_document_image(render_path, doc, planes));
                    image_ms = ms_since(start);
                }
                if (output == "-") spt::write_file_atomic("-", to_stdout);
            } catch (...) {
                for (const auto& f : staged) spt::discard_staged(f);
                throw;
            }
            spt::commit_together(staged);
            if (timing)
                std::cerr << spt::json_line({{"read", read_ms}, {"edit", edit_ms}, {"write", write_ms}, {"render", render_ms},
                                            {"write_image", image_ms}}) << "\n";
        });
}

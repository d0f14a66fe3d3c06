// splinetree-make MANIFEST.json | IMAGES_OR_FOLDERS... --out DIR: the make-style driver.
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <thread>

#include "spt/cli.hpp"
#include "spt/edit_script.hpp"
#include "spt/make.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
    std::vector<std::string> positional;
    std::string out_dir, cache_dir, report, preset, shard, tool_key = "binary", progress = "auto";
    bool dry_run = false, stop_on_error = false, keep_going = false;
    return spt::run_tool(
        argc, argv, "make",
        "Make-style driver with a content-addressed cache: MANIFEST.json, or IMAGES_OR_FOLDERS... --out DIR\n"
        "(one container per image). Reruns only the steps whose inputs, parameters or tools changed.",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("inputs", positional, "A pipeline manifest (.json), or images, folders and globs")->required();
            app.add_option("--out", out_dir, "Output folder (overrides the manifest's \"output\")");
            app.add_option("--cache", cache_dir, "Cache folder (default: OUT/.splinetree-cache)");
            app.add_flag("-n,--dry-run", dry_run, "Print what would run, run nothing");
            app.add_flag("-k,--keep-going", keep_going, "Go on past failing images (the default)");
            app.add_flag("-S,--stop", stop_on_error, "Stop starting steps after the first failure");
            app.add_option("--report", report, "Write an HTML report (and its .json twin) in the output folder");
            app.add_option("--preset", preset, "Short form: encode preset")->check(CLI::IsMember({"paper", "compact"}));
            app.add_option("--shard", shard, "Run slice I of N (I/N, 0-based) of the images sorted by input key");
            app.add_option("--tool-key", tool_key,
                           "What identifies a stage tool in the keys: binary (--version line + XXH64 of the executable) "
                           "or version (the --version line only; for caches shared by machines with other builds)")
                ->check(CLI::IsMember({"binary", "version"}))->capture_default_str();
            app.add_option("--progress", progress, "auto (a bar on a terminal), bar, or lines")
                ->check(CLI::IsMember({"auto", "bar", "lines"}))->capture_default_str();
        },
        [&](const spt::CommonOptions& common) {
            namespace mk = spt::make;
            mk::Manifest m;
            const bool manifest = positional.size() == 1 && fs::path(positional[0]).extension() == ".json";
            if (manifest) {
                m = mk::load_manifest(positional[0]);
                if (!preset.empty()) m.encode["preset"] = preset;
            } else {
                if (out_dir.empty()) spt::fail(spt::kExitUsage, "the short form needs --out DIR (or give a manifest .json)");
                for (const auto& p : positional) {
                    if (fs::path(p).extension() == ".json")
                        spt::fail(spt::kExitUsage, p + ": a manifest must be the only argument");
                    mk::InputSpec in;
                    in.path = p;  // a pattern of the user's own: no folder of ours to escape
                    m.inputs.push_back(in);
                }
                if (!preset.empty()) m.encode["preset"] = preset;
            }
            if (!out_dir.empty()) m.out_dir = out_dir;
            if (!report.empty()) m.report = report;
            m.cache_dir = !cache_dir.empty() ? cache_dir : !m.cache_dir.empty() ? m.cache_dir : (fs::path(m.out_dir) / ".splinetree-cache").string();

            mk::RunOptions o;
            o.jobs = common.threads > 0 ? common.threads : int(std::max(1u, std::thread::hardware_concurrency()));
            o.dry_run = dry_run;
            o.keep_going = !stop_on_error;
            o.quiet = common.quiet;
            o.hash_binaries = tool_key == "binary";
            o.progress_tty = progress == "bar" || (progress == "auto" && ::isatty(2));
            if (!shard.empty()) {
                const auto slash = shard.find('/');
                int i = -1, n = 0;
                try {
                    if (slash == std::string::npos) throw std::invalid_argument("");
                    std::size_t used = 0;
                    i = std::stoi(shard.substr(0, slash), &used);
                    if (used != slash) throw std::invalid_argument("");
                    n = std::stoi(shard.substr(slash + 1), &used);
                    if (used != shard.size() - slash - 1) throw std::invalid_argument("");
                } catch (const std::exception&) {
                    i = -1;
                }
                if (n < 1 || i < 0 || i >= n) spt::fail(spt::kExitUsage, "--shard " + shard + ": expected I/N with 0 <= I < N");
                o.shard_index = i;
                o.shard_count = n;
            }

            // Edit scripts are checked before anything runs: a bad one would fail every image.
            for (const auto& script : m.edits) (void)spt::edit::read_script(script);
            std::vector<mk::Image> images = mk::expand_inputs(m);
            if (images.empty())
                spt::fail(spt::kExitNoInput, (manifest ? positional[0] : std::string("inputs")) + ": no input images found");
            mk::hash_images(images);
            const auto selected = mk::select_shard(images, o.shard_index, o.shard_count);
            const std::size_t in_shard = std::size_t(std::count(selected.begin(), selected.end(), true));
            // A shard computes its images' report steps too (rebuilds, icicles, metrics), so that
            // the unsharded run that writes the report finds them all cached.
            const bool write_report = !m.report.empty() && o.shard_count == 1;
            if (!m.report.empty() && o.shard_count > 1 && !common.quiet)
                std::cerr << "splinetree-make: the report is written by an unsharded run (which finds every step cached)\n";
            const mk::Plan plan = mk::build_plan(m, std::move(images), selected);
            mk::check_output_paths(m, plan);
            const mk::RunSummary s = mk::run_plan(m, plan, o);
            if (dry_run) return;
            if (write_report) mk::write_report(m, plan, s);

            if (!common.quiet || s.failed || s.skipped) {
                std::string shard_text = o.shard_count > 1 ? " (shard " + shard + ": " + std::to_string(in_shard) + " of " +
                                                                 std::to_string(plan.images.size()) + " images)"
                                                           : "";
                char secs[32];
                std::snprintf(secs, sizeof secs, "%.2f s", s.seconds);
                if (s.ran == 0 && s.failed == 0 && s.skipped == 0)
                    std::cerr << "splinetree-make: nothing to do: all " << s.cached << " steps up to date" << shard_text
                              << (s.published ? ", " + std::to_string(s.published) + " outputs restored" : std::string()) << " ("
                              << secs << ")\n";
                else
                    std::cerr << "splinetree-make: " << s.ran << " steps ran, " << s.cached << " up to date, " << s.failed
                              << " failed, " << s.skipped << " skipped" << shard_text << " in " << secs << "\n";
                for (const auto& f : s.failures) std::cerr << "splinetree-make:   failed: " << f << "\n";
                for (const auto& r : s.removed)
                    std::cerr << "splinetree-make:   removed stale output " << r << " (not made from the current input)\n";
                if (s.failed || s.skipped)
                    std::cerr << "splinetree-make: " << s.failed_images << " of " << in_shard << " images failed\n";
            }
            if (s.exit_code != 0) throw spt::Error(s.exit_code, std::to_string(s.failed) + " step(s) failed (see above)");
        });
}

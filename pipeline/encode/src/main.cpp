// splinetree-encode IMAGE -o OUT.spt: the whole one-time encode in one process.
// splinetree-encode --batch LIST: the same for every job of LIST (IMAGE<TAB>OUTPUT.spt), in one
// process, so that the image module is loaded once for a whole image set.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/encode_stage.hpp"
#include "spt/fit_options.hpp"
#include "spt/image_io.hpp"
#include "spt/job_list.hpp"
#include "spt/pack_options.hpp"
#include "spt/parallel.hpp"
#include "spt/skeletonize_options.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
    bool timing = false, quiet = false, batch = false;  // batch: timing lines name their image
};

// One image: encode, write (staged under a temporary name, renamed when complete). Returns
// what the single run prints on stderr (the timing line, then the summary).
std::string encode_one(const std::string& input, const std::string& output, const spt::EncodeParams& params,
                       int threads, const Options& o) {
    spt::refuse_output_over_input(input, output);
    spt::EncodeTimings t;
    const spt::Document doc = spt::encode_image(input, params, threads, &t);
    const auto write_start = Clock::now();
    spt::write_container(doc, output, threads);
    const double write_ms = std::chrono::duration<double, std::milli>(Clock::now() - write_start).count();
    std::string text;
    if (o.timing) {
        nlohmann::json line{{"read", t.read_ms}, {"tree", t.tree_ms}, {"skeletonize", t.skeletonize_ms},
                            {"fit", t.fit_ms}, {"pack", t.pack_ms}, {"write", write_ms}};
        if (o.batch) line["input"] = input;
        text += spt::json_line(line) + "\n";
    }
    if (!o.quiet) {
        text += "splinetree-encode: " + input + ":";
        for (const auto& c : doc.channels)
            text += " " + c.name + " " + std::to_string(c.tree.size()) + " nodes, " +
                    std::to_string(c.splines.degree.size()) + " splines, " + std::to_string(c.splines.x.size()) +
                    " control points;";
        text += "\n";
    }
    return text;
}

struct Job {
    std::string image, output;
    std::size_t line;
};

// The whole list, checked before any job runs: two fields a line, no stdin/stdout, and no two
// jobs writing one file or a job writing over another's image (jobs run at once).
std::vector<Job> read_jobs(const std::string& list) {
    const std::vector<std::uint8_t> bytes = spt::read_file_bytes(list);
    const std::string name = spt::shown_path(list);
    std::vector<Job> jobs;
    for (const spt::ListLine& l : spt::split_job_list({reinterpret_cast<const char*>(bytes.data()), bytes.size()})) {
        auto bad = [&](const std::string& what) { spt::bad_list_line(name, l.line, what); };
        if (l.fields.size() != 2)
            bad(std::to_string(l.fields.size()) + (l.fields.size() == 1 ? " field" : " fields") +
                ": expected IMAGE<TAB>OUTPUT.spt (fields are separated by tabs)");
        Job job{l.fields[0], l.fields[1], l.line};
        if (job.image.empty() || job.output.empty()) bad("empty IMAGE or OUTPUT.spt");
        if (job.image == "-" || job.output == "-") bad("'-' (stdin or stdout) cannot be a path of a job");
        if (spt::clearly_same_file(job.image, job.output)) bad("OUTPUT.spt names the job's image");
        jobs.push_back(std::move(job));
    }
    if (jobs.empty()) spt::fail(spt::kExitNoInput, name + ": no jobs (every line is blank or a comment)");
    // Paths as written, made absolute and normal: a clash through links is not looked for.
    std::map<std::string, std::size_t> written, read;
    const auto key = [](const std::string& p) { return std::filesystem::absolute(p).lexically_normal().string(); };
    for (const Job& job : jobs) read.emplace(key(job.image), job.line);
    for (const Job& job : jobs) {
        const auto [at, fresh] = written.emplace(key(job.output), job.line);
        if (!fresh)
            spt::bad_list_line(name, job.line, job.output + ": also the output of line " + std::to_string(at->second));
        if (const auto r = read.find(at->first); r != read.end())
            spt::bad_list_line(name, job.line, job.output + ": the image of line " + std::to_string(r->second));
    }
    return jobs;
}

// Jobs run `threads` at a time, each on one thread (an image set's throughput: small images
// leave a per-node loop little to share). Each job writes what the single run writes; messages
// come out in list order whatever finishes first; the exit code is the first failure's.
void run_batch(const std::string& list, const spt::EncodeParams& params, int threads, const Options& o) {
    const std::vector<Job> jobs = read_jobs(list);
    const std::string name = spt::shown_path(list);
    std::vector<std::optional<std::string>> said(jobs.size());
    std::vector<int> code(jobs.size(), 0);
    std::size_t next_to_say = 0;
    spt::parallel_for(jobs.size(), threads, [&](int, std::size_t i) {
        const Job& job = jobs[i];
        std::string text;
        try {
            text = encode_one(job.image, job.output, params, 1, o);
        } catch (const std::exception&) {
            const spt::Failure f = spt::current_failure();
            code[i] = f.exit_code;
            text = spt::job_failure_line("splinetree-encode", name, job.line, job.image, f.message);
        }
        const std::lock_guard lock(spt::stderr_mutex());  // not while another job reads its image
        said[i] = std::move(text);
        for (; next_to_say < jobs.size() && said[next_to_say]; ++next_to_say) std::cerr << *said[next_to_say];
    });
    std::size_t failed = 0, first = 0;
    for (std::size_t i = jobs.size(); i-- > 0;)
        if (code[i] != 0) {
            ++failed;
            first = i;
        }
    spt::finish_batch("splinetree-encode", name, jobs.size(), failed, code[first], jobs[first].line, o.quiet);
}

}  // namespace

int main(int argc, char** argv) {
    const bool batch = spt::batch_requested(argc, argv);
    std::string input, output, list;
    Options o;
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
            if (!batch) {
                app.add_option("image", input, "Input image (any format OpenImageIO reads)")->required();
                app.add_option("-o,--output", output, "Archival container ('-' = stdout)")->required();
            }
            app.add_option("--batch", list,
                           "Encode every job of LIST in one process: one job a line, IMAGE<TAB>OUTPUT.spt ('-' = "
                           "stdin); -j jobs at a time, each on one thread")
                ->type_name("LIST");
            app.add_option("--preset", params.preset, "paper (the paper's tool) or compact (SDMD-like, L=10)")
                ->check(CLI::IsMember({"paper", "compact"}))->capture_default_str();
            app.add_flag("--timing", o.timing, "Print phase timings (ms) as JSON on stderr");
            spt::add_tree_options(app, params.tree);
            spt::add_skeletonize_options(app, params.skeletonize);
            spt::add_fit_options(app, params.fit);
            spt::add_pack_options(app, params.pack, false);
        },
        [&](const spt::CommonOptions& common) {
            o.quiet = common.quiet;
            o.batch = batch;
            // --lossless promises the input's samples back: the preset's filters, which merge
            // nodes, apply only when asked for on the command line.
            if (params.tree.params.lossless) {
                if (cli->get_option("--min-area")->count() == 0) params.tree.params.min_area = 0;
                if (cli->get_option("--layers")->count() == 0) params.tree.params.layers = 0;
            }
            if (batch)
                run_batch(list, params, common.threads, o);
            else
                std::cerr << encode_one(input, output, params, common.threads, o);
        });
}

// splinetree make: the make-style driver (DESIGN.md §4.7, issue #8).
//
// A manifest (or the short form IMAGES... --out DIR) is expanded into a DAG of steps per image:
//   encode(image) -> [edit(spt, scripts...)] -> reconstruct(spt) / icicle(spt) / ssim / thumbnails
// Each step's key is XXH64 over a canonical JSON of: the stage, the tool identity (its --version
// line, which names the container version it writes, and by default the XXH64 of the executable),
// the canonical parameters, the XXH64 of every input file's bytes (for a step downstream, the bytes
// its upstream step produced) and, for encode, the input's file name (recorded in META). The key is
// computed before the step runs; results live in a content-addressed cache, published there by
// rename, so a killed run or two drivers on the same cache never leave a partial entry.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace spt::make {

// ---- hashing ---------------------------------------------------------------------------------
std::uint64_t hash_bytes(const void* data, std::size_t size, std::uint64_t seed = 0);
// XXH64 of a file's bytes; throws spt::Error 66 (missing) / 74 (read error).
std::uint64_t hash_file(const std::string& path, std::uint64_t* size_out = nullptr);
std::string hex16(std::uint64_t v);

// Writes `text` to `path` through a temporary beside it (named with `tag`) and a rename.
void write_text_atomic(const std::filesystem::path& path, const std::string& text, const std::string& tag);

// ---- manifest ----------------------------------------------------------------------------------
struct InputSpec {
    enum Kind { Auto, File, Folder, Glob, List } kind = Auto;
    std::string path;              // resolved against the manifest's folder
    bool recursive = false;        // folders
    nlohmann::json encode = nlohmann::json::object();  // per-input encode overrides
    // The glob(3) pattern: `path` with the manifest folder's own metacharacters escaped, so that
    // a folder named "proj[1]" is taken literally ("" = `path` itself, as on the command line).
    std::string pattern = {};
};

struct Manifest {
    std::string source;            // manifest file ("" for the short form)
    std::vector<InputSpec> inputs;
    nlohmann::json encode = nlohmann::json::object();       // option name -> value (preset included)
    std::vector<std::string> edits;                          // edit scripts, applied in order
    nlohmann::json reconstruct = nlohmann::json::object();
    nlohmann::json icicle = nlohmann::json::object();
    bool containers = true, rebuilt = false, icicles = false;
    std::string report;            // report.html path ("" = none); the JSON twin is report.json
    std::string out_dir, cache_dir;
};

// Parses and checks a manifest file (errors name the file and the JSON path; exit 64/65/66).
Manifest load_manifest(const std::string& path);
Manifest parse_manifest(const nlohmann::json& doc, const std::string& source, const std::string& base_dir);

struct Image {
    std::string path;              // as given (resolved)
    std::string name;              // output base name (file stem)
    nlohmann::json encode;         // effective encode options
    std::uint64_t size = 0;
    std::string hash;              // XXH64 of the bytes ("" when unreadable)
    std::string error;             // set when the file cannot be read
    int exit_code = 0;
};

// What identifies a file: its absolute path with the folder's symbolic links resolved, the file
// name kept (so "ph/a.png" and "/abs/ph/a.png" are one file, a link b.png -> a.png is another).
std::string file_identity(const std::string& path);

// Expands the inputs (files, folders, globs, list files) into images, sorted by path, deduplicated.
// Two images with the same stem are a usage error (their outputs would collide).
std::vector<Image> expand_inputs(const Manifest& m);
// Reads every image's size and XXH64 (a missing or unreadable file sets Image::error).
void hash_images(std::vector<Image>& images);
// Shard I of N: images sorted by their input key (XXH64 of name and content hash), every N-th
// from the I-th, so any machine computes the same slices.
std::vector<bool> select_shard(const std::vector<Image>& images, int index, int count);

// Option object -> argv ("--name value", flags for true, nothing for false), sorted by name.
std::vector<std::string> options_to_args(const nlohmann::json& options, const std::string& where);

// ---- the plan ------------------------------------------------------------------------------------
// Metrics: SSIM of the rebuild against the input and both thumbnails, one JSON (for the report).
enum class Stage { Encode, Edit, Reconstruct, Icicle, Metrics };
const char* stage_name(Stage s);
bool is_threaded(Stage s);        // a splinetree stage with its own -j (the others: splinetree-make-metrics)
std::string tool_program(Stage s);

struct Publish {
    std::string path;   // final output path
};

struct Step {
    Stage stage;
    int image = -1;
    std::vector<int> deps;                 // upstream steps, their outputs are this step's inputs
    bool uses_image = false;               // the image file is an input too (encode, ssim, thumb)
    std::vector<std::string> extra_files;  // edit scripts
    std::vector<std::string> args;         // canonical options (external stages)
    std::string ext;                       // extension of the result
    std::vector<Publish> publish;          // where the result is copied
    int priority = 0;                      // higher first
};

struct Plan {
    std::vector<Image> images;
    std::vector<Step> steps;               // topological order
    int encode_of(int image) const;        // -1 when not part of the plan
    std::vector<int> final_container;      // per image: the step whose .spt is the final container
    std::vector<int> rebuilt, icicle, metrics;  // per image, -1 when absent
};

// Builds the steps of every image with selected[i] (the shard).
Plan build_plan(const Manifest& m, std::vector<Image> images, const std::vector<bool>& selected);

// ---- tools ---------------------------------------------------------------------------------------
struct Tool {
    std::string path;
    std::string version;      // first line of --version
    std::string container;    // container version it writes ("1.0")
    std::string identity;     // what enters the key
};
// Looks for splinetree-STAGE beside this executable, then on PATH. Empty path when missing.
std::string find_tool(const std::string& program);
// Runs PATH --version (and hashes the executable); `memo` (path -> stat stamp and results) skips
// both while the file's device, inode, size and mtime are unchanged.
Tool probe_tool(const std::string& path, bool hash_binary, nlohmann::json* memo = nullptr);

// ---- running -------------------------------------------------------------------------------------
struct RunOptions {
    int jobs = 1;
    bool dry_run = false;
    bool keep_going = true;
    bool quiet = false;
    bool hash_binaries = true;  // tool identity: --version line + XXH64 of the executable
    int shard_index = 0, shard_count = 1;
    bool progress_tty = false;
};

struct StepResult {
    enum State { Pending, Cached, Ran, Failed, Skipped } state = Pending;
    std::string key;
    std::string object;       // cache path of the result
    std::string hash;         // XXH64 of the result bytes
    std::uint64_t size = 0;
    double ms = 0;            // wall time of the run that produced it (from the cache entry)
    int threads = 1;
    int exit_code = 0;
    std::string error;
};

struct RunSummary {
    int ran = 0, cached = 0, failed = 0, skipped = 0, published = 0;
    int failed_images = 0;
    int exit_code = 0;
    double seconds = 0;
    std::vector<StepResult> results;
    std::vector<std::string> failures;  // one line each, naming the image
    std::vector<std::string> removed;   // outputs of failed steps left by earlier runs, now removed
};

// Runs (or, with dry_run, prints) the plan. Never throws for a failing step; throws spt::Error for
// setup problems (cache not writable, tools missing).
RunSummary run_plan(const Manifest& m, const Plan& plan, const RunOptions& o);

// ---- images, SSIM, thumbnails (library spt_make_metrics, tool splinetree-make-metrics) -----------
// Kept out of the driver so that it does not load OpenImageIO (hundreds of shared libraries, a
// large part of a second at start-up): a fully cached run starts and ends in milliseconds.
struct Pixels {
    int width = 0, height = 0, channels = 0;
    double max_value = 255;       // data range
    std::vector<double> samples;  // interleaved
};
Pixels read_pixels(const std::string& path);   // throws spt::Error 65/66

// Mean SSIM (Wang et al. 2004): Gaussian window 11x11, sigma 1.5, K1 0.01, K2 0.03, population
// covariances, data range L; the mean over pixels at least 5 px from the border, averaged over
// channels (= skimage structural_similarity(gaussian_weights=True, use_sample_covariance=False)).
double ssim(const Pixels& a, const Pixels& b, double data_range);
// One plane version (exposed for tests).
double ssim_plane(const double* a, const double* b, int width, int height, int stride, double data_range);

// Box-filtered thumbnail at most `size` px on its long side, 8-bit gray or RGB (alpha dropped).
void write_thumbnail(const std::string& image, const std::string& out_png, int size);
// The Metrics step: {"width", "height", "channels", "ssim", "thumbnail_input", "thumbnail_rebuilt"}
// (thumbnails as base64 PNG).
nlohmann::json image_metrics(const std::string& image, const std::string& rebuilt, int thumbnail_size,
                             const std::string& scratch_dir);
std::string base64_encode(const std::string& bytes);
std::string base64_decode(const std::string& text);  // throws spt::Error 65 on bad input

// ---- report ------------------------------------------------------------------------------------------
// report.html (relative to the output folder unless absolute) and its thumbnails folder.
std::filesystem::path report_path(const Manifest& m);
std::filesystem::path report_files_dir(const Manifest& m);
// A thumbnail of the report: `kind` "input" or "rebuilt" (REPORT_files/NAME.KIND.png).
std::filesystem::path report_thumbnail(const Manifest& m, const std::string& name, const std::string& kind);

// The JSON twin of the report: report.html -> report.json.
std::filesystem::path report_json_path(const Manifest& m);
// Refuses (exit 64) an output that would overwrite an input image, and a report whose HTML, JSON
// twin or thumbnails would overwrite a published output, an input image or each other, or whose
// path is a folder.
void check_output_paths(const Manifest& m, const Plan& plan);

// Writes report.html and its JSON twin (returns the JSON).
nlohmann::json write_report(const Manifest& m, const Plan& plan, const RunSummary& summary);

}  // namespace spt::make

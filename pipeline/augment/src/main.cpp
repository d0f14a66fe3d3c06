// splinetree-augment IN.spt... -o OUT_PREFIX --count N --seed S: the paper's random
// per-control-point perturbations (§4.3), rendered to exactly N images per input,
// OUT_PREFIX-0001.png ... (with several inputs OUT_PREFIX must contain {stem}).
#include <chrono>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>

#include <sys/stat.h>

#include "spt/augment.hpp"
#include "spt/channel_option.hpp"
#include "spt/cli.hpp"
#include "spt/cli_checks.hpp"
#include "spt/container.hpp"
#include "spt/image_io.hpp"
#include "spt/node_list.hpp"
#include "spt/parallel.hpp"
#include "spt/render_image.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Images one run may write (inputs x count): every name is made up front.
constexpr std::size_t kMaxImages = 10'000'000;

// "MIN,MAX" -> range.
spt::PerturbRange parse_range(const std::string& text, const std::string& option) {
    const auto comma = text.find(',');
    try {
        if (comma == std::string::npos) throw std::invalid_argument(text);
        std::size_t used = 0;
        const std::string a = text.substr(0, comma), b = text.substr(comma + 1);
        spt::PerturbRange r;
        r.min = std::stod(a, &used);
        if (used != a.size()) throw std::invalid_argument(text);
        r.max = std::stod(b, &used);
        if (used != b.size()) throw std::invalid_argument(text);
        return r;
    } catch (const std::logic_error&) {
        spt::fail(spt::kExitUsage, option + " '" + text + "' is not MIN,MAX");
    }
}

std::string output_name(const std::string& prefix, const std::string& stem, std::size_t index, std::size_t count) {
    std::string p = prefix;
    for (auto at = p.find("{stem}"); at != std::string::npos; at = p.find("{stem}", at + stem.size()))
        p.replace(at, 6, stem);
    std::string number = std::to_string(index);
    const std::size_t width = std::max<std::size_t>(4, std::to_string(count).size());
    if (number.size() < width) number.insert(0, width - number.size(), '0');
    return p + "-" + number + ".png";
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> inputs;
    std::string prefix, nodes_text, channel, centre = "node";
    std::string displacement = "-15,15", radius_scale = "0.75,1.5", rotation = "-15,15", scale = "0.75,1.5";
    std::size_t count = 0;
    std::uint64_t seed = 0;
    double sigma_factor = 1.0, coherence = 0.0;
    bool clamp = false, timing = false;
    return spt::run_tool(
        argc, argv, "augment",
        "Random per-control-point perturbations (displacement, radius scale, rotation, scale; the paper's §4.3) "
        "rendered to N images per input",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("inputs", inputs, "Containers with splines (encode output)")->required();
            app.add_option("-o,--output", prefix,
                           "Output prefix: writes PREFIX-0001.png ... PREFIX-N.png; with several inputs it must "
                           "contain {stem} (the input's file name without extension), e.g. out/{stem}")
                ->required();
            app.add_option("-n,--count", count, "Variants per input (at most 10^7 images per run)")
                ->required()
                ->check(CLI::Range(std::size_t(1), kMaxImages));
            app.add_option("--seed", seed, "Seed: the same seed gives the same images, byte for byte, for any -j")
                ->check(spt::kUnsigned64)
                ->capture_default_str();
            app.add_option("--nodes", nodes_text, "Nodes to perturb, e.g. 1,5,10-20 (default: every node but the root)");
            app.add_option("--channel", channel, "Perturb only this channel, by name or index (default: all)");
            app.add_option("--displacement", displacement, "Displacement range MIN,MAX in px (per CP, x and y)")
                ->capture_default_str();
            app.add_option("--radius-scale", radius_scale, "Radius scale range MIN,MAX")->capture_default_str();
            app.add_option("--rotation", rotation, "Rotation range MIN,MAX in degrees, about the centre")
                ->capture_default_str();
            app.add_option("--scale", scale, "Scale range MIN,MAX, about the centre")->capture_default_str();
            app.add_option("--sigma-factor", sigma_factor,
                           "Deviation = F * (max - min), mean = (min + max) / 2. 1 = the paper's statement (strong); "
                           "0.1667 = the range spans +-3 sigma (saner)")
                ->capture_default_str();
            app.add_option("--coherence", coherence,
                           "Draw the parameters from a smooth random field with this correlation length (px) shared "
                           "by all nodes, instead of independently per control point (0 = the paper)")
                ->capture_default_str();
            app.add_flag("--clamp", clamp, "Clamp every draw to its [min, max] range");
            app.add_option("--centre", centre,
                           "Centre of rotation and scale: node (centroid of the node's control points), selection "
                           "(centroid of all perturbed control points of the channel) or image")
                ->check(CLI::IsMember({"node", "selection", "image"}))->capture_default_str();
            app.add_flag("--timing", timing, "Print timings (read, generate; ms) as JSON on stderr");
        },
        [&](const spt::CommonOptions& common) {
            const auto start = Clock::now();
            spt::PerturbParams params;
            params.displacement = parse_range(displacement, "--displacement");
            params.radius_scale = parse_range(radius_scale, "--radius-scale");
            params.rotation = parse_range(rotation, "--rotation");
            params.scale = parse_range(scale, "--scale");
            params.sigma_factor = sigma_factor;
            params.clamp = clamp;
            params.coherence_px = coherence;
            params.centre = centre == "selection" ? spt::PerturbCentre::Selection
                            : centre == "image"   ? spt::PerturbCentre::Image
                                                  : spt::PerturbCentre::Node;
            spt::validate(params);
            const bool templated = prefix.find("{stem}") != std::string::npos;
            if (inputs.size() > 1 && !templated)
                spt::fail(spt::kExitUsage, "-o '" + prefix + "': with several inputs the prefix must contain {stem}");

            if (inputs.size() > kMaxImages / count)
                spt::fail(spt::kExitUsage, std::to_string(inputs.size()) + " inputs x --count " + std::to_string(count) +
                                               " images is more than 10^7 in one run");
            // Read and check every input first: a bad input fails before any image is written.
            std::vector<spt::Document> docs(inputs.size());
            std::vector<std::string> channels(inputs.size());  // --channel as a name, per input
            std::vector<std::string> stems(inputs.size());
            std::vector<std::uint64_t> name_hash(inputs.size());
            for (std::size_t i = 0; i < inputs.size(); ++i) {
                if (inputs[i] == "-") spt::fail(spt::kExitUsage, "inputs must be files, not '-'");
                docs[i] = spt::read_container(inputs[i]);
                if (docs[i].channels.empty()) spt::fail(spt::kExitData, inputs[i] + ": container has no channels");
                if (!channel.empty()) channels[i] = spt::pick_channel(docs[i], channel, inputs[i]).name;
                for (const auto& c : docs[i].channels)
                    if (!c.has_splines)
                        spt::fail(spt::kExitData, inputs[i] + ": channel " + c.name +
                                                      " has no splines: run `splinetree encode` (or fit-splines) first");
            }
            // Ids are checked against each perturbed channel below; the largest tree bounds the
            // list first, so that a huge range fails at once instead of being spelled out.
            std::size_t most_nodes = 0;
            for (const auto& doc : docs)
                for (const auto& c : doc.channels) most_nodes = std::max(most_nodes, c.tree.size());
            const std::vector<std::uint32_t> nodes =
                nodes_text.empty() ? std::vector<std::uint32_t>{}
                                   : spt::naming_file(inputs.size() == 1 ? inputs[0] : "--nodes",
                                                      [&] { return spt::parse_node_list(nodes_text, most_nodes); });
            for (std::size_t i = 0; i < inputs.size(); ++i) {
                try {  // selection and channel checks on a throwaway copy of the splines
                    spt::Document probe;
                    probe.width = docs[i].width;
                    probe.height = docs[i].height;
                    probe.channels = docs[i].channels;
                    spt::perturb_document(probe, params, 0, nodes, channels[i]);
                } catch (const spt::Error& e) {
                    spt::fail(e.exit_code, inputs[i] + ": " + e.what());
                }
                stems[i] = fs::path(inputs[i]).stem().string();
                name_hash[i] = spt::fnv1a64(stems[i].data(), stems[i].size());
            }
            for (std::size_t a = 0; a + 1 < inputs.size(); ++a)
                for (std::size_t b = a + 1; b < inputs.size(); ++b)
                    if (output_name(prefix, stems[a], 1, count) == output_name(prefix, stems[b], 1, count))
                        spt::fail(spt::kExitUsage, inputs[a] + " and " + inputs[b] + " would write the same files " +
                                                       output_name(prefix, stems[a], 1, count) + " ...");
            // An input's variants share a directory: checked before any of the names is made.
            for (std::size_t i = 0; i < (templated ? inputs.size() : 1); ++i) {
                const std::string first = output_name(prefix, stems[i], 1, count);
                const fs::path dir = fs::path(first).parent_path();
                std::error_code ec;
                if (!dir.empty() && !fs::is_directory(dir, ec))
                    spt::fail(spt::kExitCantCreate, first + ": directory " + dir.string() + " does not exist");
            }
            std::set<std::pair<dev_t, ino_t>> input_files;
            for (const auto& in : inputs) {
                struct stat st {};
                if (::stat(in.c_str(), &st) == 0) input_files.emplace(st.st_dev, st.st_ino);
            }
            std::vector<std::string> outputs;
            for (std::size_t i = 0; i < inputs.size(); ++i)
                for (std::size_t k = 1; k <= count; ++k) {
                    outputs.push_back(output_name(prefix, stems[i], k, count));
                    struct stat st {};
                    if (::stat(outputs.back().c_str(), &st) == 0 && input_files.count({st.st_dev, st.st_ino}) != 0)
                        spt::fail(spt::kExitUsage, outputs.back() + ": -o names an input file (it would be replaced)");
                }
            const double read_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();

            // One work item per (input, variant); every item writes only its own file.
            const auto gen_start = Clock::now();
            const std::size_t items = outputs.size();
            const int threads = spt::resolve_threads(common.threads);
            const int render_threads = items >= std::size_t(threads) ? 1 : threads;
            std::vector<spt::Document> scratch(static_cast<std::size_t>(threads));
            std::vector<std::size_t> scratch_input(std::size_t(threads), std::size_t(-1));
            std::vector<std::uint8_t> written(items, 0);
            try {
                spt::parallel_for(items, items >= std::size_t(threads) ? threads : 1, [&](int w, std::size_t item) {
                    const std::size_t i = item / count, k = item % count;
                    spt::Document& doc = scratch[std::size_t(w)];
                    if (scratch_input[std::size_t(w)] != i) {
                        doc = docs[i];
                        scratch_input[std::size_t(w)] = i;
                    } else {  // restore the control points from the original
                        for (std::size_t c = 0; c < doc.channels.size(); ++c) {
                            doc.channels[c].splines.x = docs[i].channels[c].splines.x;
                            doc.channels[c].splines.y = docs[i].channels[c].splines.y;
                            doc.channels[c].splines.r = docs[i].channels[c].splines.r;
                        }
                    }
                    spt::perturb_document(doc, params, spt::variant_seed(seed, name_hash[i], k + 1), nodes, channels[i]);
                    spt::RenderOptions options;
                    options.threads = render_threads;
                    // A perturbation can throw splines far off the image: the error names the variant.
                    const spt::PlaneImage planes = spt::naming_file(
                        inputs[i] + " (variant " + std::to_string(k + 1) + ")", [&] { return spt::render_document(doc, options); });
                    spt::write_document_image(outputs[item], doc, planes);
                    written[item] = 1;
                });
            } catch (...) {
                // No partial output: remove what this run wrote.
                for (std::size_t item = 0; item < items; ++item)
                    if (written[item]) {
                        std::error_code ec;
                        fs::remove(outputs[item], ec);
                    }
                throw;
            }
            const double gen_ms = std::chrono::duration<double, std::milli>(Clock::now() - gen_start).count();
            if (timing) std::cerr << spt::json_line({{"read", read_ms}, {"generate", gen_ms}, {"images", items}}) << "\n";
            if (!common.quiet)
                std::cerr << "splinetree-augment: " << items << " images from " << inputs.size() << " input"
                          << (inputs.size() == 1 ? "" : "s") << " (" << outputs.front() << " ...)\n";
        });
}

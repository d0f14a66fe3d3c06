#include "spt/encode_stage.hpp"

#include <chrono>
#include <cstring>
#include <filesystem>

#include "spt/errors.hpp"

namespace spt {

EncodeParams encode_preset(const std::string& name) {
    EncodeParams p;
    p.preset = name;
    if (name == "paper") {
        p.tree.params.connectivity = 8;
        p.tree.params.min_area = 0.0001;
        p.skeletonize.saliency = 1.0;
        p.fit.tolerance_diagonal = 0.002;
    } else if (name == "compact") {
        p.tree.params.connectivity = 8;
        p.tree.params.min_area = 0.0001;
        p.tree.params.layers = 10;
        p.tree.params.interval = 5;
        p.skeletonize.saliency = 0.5;
        p.skeletonize.min_fragment = 0.04;
        p.fit.tolerance_diagonal = 0.002;
        p.fit.spill_allowance_px = -1;  // plain fit: fewer control points, faster
    } else {
        fail(kExitUsage, "unknown preset '" + name + "' (known: paper, compact)");
    }
    return p;
}

std::string preset_from_argv(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--preset") == 0 && i + 1 < argc) return argv[i + 1];
        if (std::strncmp(argv[i], "--preset=", 9) == 0) return argv[i] + 9;
    }
    return "paper";
}

Document encode_image(const std::string& path, EncodeParams params, int threads, EncodeTimings* timings) {
    using clock = std::chrono::steady_clock;
    auto ms_since = [](clock::time_point t) { return std::chrono::duration<double, std::milli>(clock::now() - t).count(); };
    EncodeTimings local;
    EncodeTimings& t = timings ? *timings : local;

    params.tree.resolve();
    params.pack.lossless = params.pack.lossless || params.tree.params.lossless;
    auto start = clock::now();
    const PlaneImage image = read_image(path, params.tree.read);
    const std::string hash = file_content_hash(path);
    t.read_ms = ms_since(start);
    start = clock::now();
    Document doc = naming_file(path, [&] {
        return build_tree_document(image, params.tree.params, std::filesystem::path(path).filename().string(), hash,
                                   threads);
    });
    record_read_options(doc, params.tree.read);
    t.tree_ms = ms_since(start);
    start = clock::now();
    // Stage errors (an option the image cannot take, such as too fine a --quant-step) name the input.
    naming_file(path, [&] { skeletonize_document(doc, params.skeletonize, threads); });
    t.skeletonize_ms = ms_since(start);
    start = clock::now();
    naming_file(path, [&] { fit_document(doc, params.fit, threads); });
    t.fit_ms = ms_since(start);
    start = clock::now();
    naming_file(path, [&] { pack_document(doc, params.pack); });
    t.pack_ms = ms_since(start);
    doc.meta["stages"]["encode"] = {{"preset", params.preset}};
    return doc;
}

}  // namespace spt

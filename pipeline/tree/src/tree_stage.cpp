#include "spt/tree_stage.hpp"

#include <cmath>

#include "spt/component_tree.hpp"
#include "spt/parallel.hpp"

namespace spt {

nlohmann::json tree_params_json(const TreeParams& params) {
    return {{"tree", params.kind == TreeKind::Max ? "max" : "min"},
            {"connectivity", params.connectivity},
            {"min_area", params.min_area},
            {"layers", params.layers},
            {"interval", params.interval},
            {"lossless", params.lossless}};
}

Document build_tree_document(const PlaneImage& image, const TreeParams& params, const std::string& input_name,
                             const std::string& input_hash, int threads) {
    Document doc;
    doc.width = image.width;
    doc.height = image.height;
    doc.bit_depth = image.bit_depth;
    doc.color_model = image.color_model;
    doc.lossless = params.lossless;
    doc.channels.resize(image.planes.size());
    const std::size_t pixels = std::size_t(image.width) * image.height;
    nlohmann::json selected_levels = nlohmann::json::object();

    std::vector<std::vector<std::uint16_t>> layer_levels(image.planes.size());
    parallel_for(image.planes.size(), threads, [&](int, std::size_t c) {
        const std::uint16_t* levels = image.planes[c].data();
        ComponentTree tree = build_component_tree(levels, image.width, image.height, image.bit_depth, params.kind,
                                                  params.connectivity);
        const std::size_t n = tree.nodes.size();
        std::vector<std::uint8_t> keep(n, 1);
        bool simplify = false;  // the area filter
        if (params.min_area > 0) {
            // A node of exactly F of the image stays: F * N within rounding of a whole number is it.
            double threshold = params.min_area * double(pixels);
            if (std::fabs(threshold - std::nearbyint(threshold)) <= 1e-12 * threshold) threshold = std::nearbyint(threshold);
            for (std::size_t i = 1; i < n; ++i)
                if (double(tree.nodes.area[i]) < threshold) keep[i] = 0, simplify = true;
        }
        if (simplify) simplify_tree(tree, keep);
        if (params.layers > 0) {
            layer_levels[c] = select_layers(levels, pixels, image.bit_depth, params.kind, params.layers, params.interval);
            quantize_tree_levels(tree, layer_levels[c], params.kind);
        }
        Channel& channel = doc.channels[c];
        channel.name = image.names[c];
        channel.kind = params.kind;
        channel.connectivity = std::uint8_t(params.connectivity);
        channel.tree = std::move(tree.nodes);
        channel.pixel_node = std::move(tree.pixel_node);
    });
    for (std::size_t c = 0; c < image.planes.size(); ++c)
        if (params.layers > 0) selected_levels[image.names[c]] = layer_levels[c];

    // META is JSON text: a file name that is not valid UTF-8 keeps U+FFFD for each bad byte (the
    // file's hash still identifies it).
    const std::string file_name = nlohmann::json::parse(
        nlohmann::json(input_name).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)).get<std::string>();
    nlohmann::json input = {{"file", file_name}, {"xxh64", input_hash}, {"format", image.source_format}};
    if (image.from_float) input["float_range"] = {image.float_lo, image.float_hi};
    if (image.orientation != 1) input["orientation"] = image.orientation;  // written back by image outputs
    doc.meta["input"] = input;
    doc.meta["stages"]["tree"] = tree_params_json(params);
    if (params.layers > 0) doc.meta["stages"]["tree"]["selected_levels"] = selected_levels;
    doc.meta["tool"] = {{"name", "splinetree"}, {"version", SPLINETREE_VERSION}};
    return doc;
}

}  // namespace spt

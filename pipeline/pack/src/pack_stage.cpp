#include "spt/pack_stage.hpp"

#include <algorithm>
#include <cmath>

#include "spt/cp_codec.hpp"
#include "spt/errors.hpp"

namespace spt {

nlohmann::json pack_params_json(const PackParams& params) {
    return {{"quant_step", params.quant_step}, {"lossless", params.lossless}};
}

void pack_document(Document& doc, const PackParams& params) {
    if (!(params.quant_step > 0) || params.quant_step > 16) fail(kExitUsage, "--quant-step must be in (0, 16] pixels");
    const bool keep_map = params.lossless || doc.lossless;
    const double step = params.quant_step;
    double reach = 0;  // the largest coordinate magnitude
    for (const Channel& channel : doc.channels) {
        if (!channel.has_splines)
            fail(kExitData, "channel " + channel.name + " has no splines: run `splinetree fit-splines` first (pack needs SPLN)");
        if (keep_map && channel.pixel_node.size() != std::size_t(doc.width) * doc.height)
            fail(kExitData, "channel " + channel.name + " has no pixel map to keep (--lossless needs the output of tree, "
                            "skeletonize or fit-splines, or a container packed with --lossless)");
        for (const auto* values : {&channel.splines.x, &channel.splines.y, &channel.splines.r})
            for (float v : *values) reach = std::max(reach, std::fabs(double(v)));
    }
    if (!(reach / 16 <= kCpMaxAbs - 1))  // no step would do: the data are at fault, not the option
        fail(kExitData, "control points reach " + std::to_string(reach) +
                            " px: too far for any quantization step (packed values stay within 2^23 - 1 steps of at most 16 px)");
    if (reach / step > kCpMaxAbs - 1)
        fail(kExitUsage, "--quant-step " + std::to_string(step) + " is too fine: control points reach " +
                             std::to_string(reach) + " px and packed values must stay within 2^23 - 1 steps");
    for (Channel& channel : doc.channels) {
        channel.has_skeletons = false;
        channel.skeletons = {};
        if (!keep_map) channel.pixel_node = {};
        // Positions to the nearest grid point; radii down to it, so that quantization never
        // grows a disc past the shape's edge (shrinking by < 1 step loses less: the union of
        // neighbouring discs still covers).
        // A radius already on the grid (as a packed file reads back: float(k * step)) stays, so
        // packing again changes nothing even where k * step is not exact in binary.
        for (float& v : channel.splines.x) v = float(std::nearbyint(double(v) / step) * step);
        for (float& v : channel.splines.y) v = float(std::nearbyint(double(v) / step) * step);
        for (float& v : channel.splines.r) {
            const double k = std::nearbyint(double(v) / step);
            if (float(k * step) != v) v = float(std::max(0.0, std::floor(double(v) / step) * step));
        }
    }
    doc.packed = true;
    doc.lossless = keep_map;
    doc.quant_step = params.quant_step;
    PackParams recorded = params;
    recorded.lossless = keep_map;
    doc.meta["stages"]["pack"] = pack_params_json(recorded);
    // A Draco decoder refuses streams of a newer Draco minor: record what wrote the file.
    doc.meta["codecs"] = codec_versions();
}

}  // namespace spt

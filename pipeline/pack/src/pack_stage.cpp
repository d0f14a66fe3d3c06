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
    for (Channel& channel : doc.channels) {
        if (!channel.has_splines)
            fail(kExitData, "channel " + channel.name + " has no splines: run `splinetree fit-splines` first (pack needs SPLN)");
        channel.has_skeletons = false;
        channel.skeletons = {};
        if (!keep_map) channel.pixel_node = {};
        // Positions to the nearest grid point; radii down to it, so that quantization never
        // grows a disc past the shape's edge (shrinking by < 1 step loses less: the union of
        // neighbouring discs still covers).
        const double step = params.quant_step;
        for (float& v : channel.splines.x) v = float(std::nearbyint(double(v) / step) * step);
        for (float& v : channel.splines.y) v = float(std::nearbyint(double(v) / step) * step);
        for (float& v : channel.splines.r) v = float(std::max(0.0, std::floor(double(v) / step) * step));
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

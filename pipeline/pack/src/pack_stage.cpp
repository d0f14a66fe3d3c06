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
        auto snap = [&](std::vector<float>& values) {
            for (float& v : values) v = float(std::nearbyint(double(v) / params.quant_step) * params.quant_step);
        };
        snap(channel.splines.x);
        snap(channel.splines.y);
        snap(channel.splines.r);
        for (float& r : channel.splines.r) r = std::max(r, 0.0f);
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

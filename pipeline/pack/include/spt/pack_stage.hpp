// The `pack` stage: the archival form of a container. Drops the intermediate skeletons (and
// the pixel map unless lossless), puts control points on a quantization grid; the writer then
// codes them with the smaller of Draco and delta+zstd (format/SPEC.md).
#pragma once

#include "spt/document.hpp"

namespace spt {

struct PackParams {
    double quant_step = 0.125;  // grid of x, y and r, in pixels
    bool lossless = false;      // keep the pixel-to-node map (exact rebuild with --source tree)
};

nlohmann::json pack_params_json(const PackParams& params);

// Needs SPLN (the output of `fit-splines`): throws spt::Error(65) naming the stage otherwise.
// Control points are rounded to the grid in memory too, so a packed document renders exactly
// like the file it is written to.
void pack_document(Document& doc, const PackParams& params);

}  // namespace spt

// Command-line options of the pack stage, shared by `pack`, `encode` and `make`.
#pragma once

#include <CLI/CLI.hpp>

#include "spt/pack_stage.hpp"

namespace spt {

inline void add_pack_options(CLI::App& app, PackParams& params, bool with_lossless_flag) {
    app.add_option("--quant-step", params.quant_step, "Quantization step of control points (x, y, r) in pixels")
        ->check(CLI::Range(1e-4, 16.0))->capture_default_str();
    if (with_lossless_flag)
        app.add_flag("--lossless", params.lossless, "Keep the pixel-to-node map (exact rebuild from the tree)");
}

}  // namespace spt

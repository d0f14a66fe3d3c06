// Command-line options of the skeletonize stage, shared by `skeletonize`, `encode` and `make`.
#pragma once

#include <CLI/CLI.hpp>

#include "spt/cli_checks.hpp"

#include "spt/skeletonize_stage.hpp"

namespace spt {

inline void add_skeletonize_options(CLI::App& app, SkeletonizeParams& params) {
    app.add_option("--saliency", params.saliency, "Saliency threshold sigma (importance / radius)")
        ->check(spt::kNonNegative)->capture_default_str();
    app.add_option("--importance-floor", params.importance_floor, "Minimum collapsed boundary length (px)")
        ->check(spt::kNonNegative)->capture_default_str();
    app.add_option("--min-fragment", params.min_fragment,
                   "Drop skeleton fragments shorter than this fraction of sqrt(W*H)")
        ->check(spt::kFraction)->capture_default_str();
    app.add_option("--fill-holes", params.fill_holes, "Fill holes of each CC smaller than this fraction of the image")
        ->check(spt::kFraction)->capture_default_str();
}

}  // namespace spt

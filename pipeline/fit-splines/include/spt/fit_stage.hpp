// The `fit-splines` stage: every skeleton branch (SKEL) -> clamped B-splines (SPLN).
#pragma once

#include "spt/document.hpp"
#include "spt/spline_fit.hpp"

namespace spt {

struct FitStageParams {
    // Position tolerance in pixels when > 0 ...
    double tolerance_px = 0.0;
    // ... else this fraction of the image diagonal (the reference tool's 0.002).
    double tolerance_diagonal = 0.002;
    double radius_tolerance_px = 0.0;  // 0 = same as the position tolerance
    int max_degree = 3;
    int max_control_points = 12;
    // Conservative radii: rebuilt discs may poke out of the skeleton's tube by at most this
    // (px); negative turns the pass off (faster encode, rebuilt shapes spill by up to ~2x the
    // tolerances).
    double spill_allowance_px = 0.2;
};

nlohmann::json fit_params_json(const FitStageParams& params);
FitParams resolve_fit_params(const FitStageParams& params, std::uint32_t width, std::uint32_t height);

// Needs SKEL (the output of `skeletonize`): throws spt::Error(65) naming the stage otherwise.
void fit_document(Document& doc, const FitStageParams& params, int threads);

}  // namespace spt

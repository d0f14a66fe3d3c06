// Command-line options of the fit-splines stage, shared by `fit-splines`, `encode` and `make`.
#pragma once

#include <CLI/CLI.hpp>

#include "spt/cli_checks.hpp"

#include "spt/fit_stage.hpp"

namespace spt {

inline void add_fit_options(CLI::App& app, FitStageParams& params) {
    app.add_option("--tolerance", params.tolerance_px, "Position tolerance in pixels (overrides --tolerance-diagonal)")
        ->check(spt::kPositive);
    app.add_option("--tolerance-diagonal", params.tolerance_diagonal, "Position tolerance as a fraction of the diagonal")
        ->check(spt::kNonNegative)->capture_default_str();
    app.add_option("--radius-tolerance", params.radius_tolerance_px, "Radius tolerance in pixels (0 = the position tolerance)")
        ->check(spt::kNonNegative);
    app.add_option("--max-degree", params.max_degree, "Highest spline degree")->check(CLI::Range(1, 3))->capture_default_str();
    app.add_option("--max-control-points", params.max_control_points, "Control points per spline before a branch is split")
        ->check(CLI::Range(4, 64))->capture_default_str();
    app.add_option("--spill-allowance", params.spill_allowance_px,
                   "Conservative radii: max spill of rebuilt discs past the skeleton (px); negative = off (faster)")
        ->check(spt::kFinite)
        ->capture_default_str();
}

}  // namespace spt

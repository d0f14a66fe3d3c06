// `encode`: tree -> skeletonize -> fit-splines -> pack in one process, with presets.
#pragma once

#include <string>

#include "spt/fit_stage.hpp"
#include "spt/pack_stage.hpp"
#include "spt/skeletonize_stage.hpp"
#include "spt/tree_options.hpp"

namespace spt {

struct EncodeParams {
    std::string preset = "paper";
    TreeCli tree;
    SkeletonizeParams skeletonize;
    FitStageParams fit;
    PackParams pack;
};

// Preset defaults (explicit options given after them override):
//   paper   - the paper's tool: 8-connected max-tree, area filter 0.01% of the image,
//             sigma 1.0, tolerance 0.002 of the diagonal, every level kept;
//   compact - SDMD-like, for compression: L = 10 layers with d = 5, sigma 0.5, fragments
//             below 4% of sqrt(W*H) dropped, tolerance 0.002 of the diagonal, plain fit
//             (no conservative radius pass).
// Throws spt::Error(64) for an unknown preset name.
EncodeParams encode_preset(const std::string& name);

// The preset named by --preset NAME / --preset=NAME in argv ("paper" when absent), so that the
// option defaults can be set before the command line is parsed.
std::string preset_from_argv(int argc, char** argv);

struct EncodeTimings {
    double read_ms = 0, tree_ms = 0, skeletonize_ms = 0, fit_ms = 0, pack_ms = 0;
};

Document encode_image(const std::string& path, EncodeParams params, int threads, EncodeTimings* timings = nullptr);

}  // namespace spt

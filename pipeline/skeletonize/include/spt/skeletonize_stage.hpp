// The `skeletonize` stage: every node's CC (node + descendants) -> skeleton branches (SKEL).
#pragma once

#include "spt/document.hpp"
#include "spt/skeleton.hpp"

namespace spt {

struct SkeletonizeParams {
    double saliency = 1.0;          // sigma: keep pixels with importance / radius >= sigma
    double importance_floor = 2.0;  // boundary arc length (px) a skeleton pixel must collapse
    double min_fragment = 0.05;     // drop skeleton fragments shorter than this * sqrt(W*H) px
    double fill_holes = 0.0001;     // fill holes of each CC smaller than this fraction of W*H
};

nlohmann::json skeletonize_params_json(const SkeletonizeParams& params);

// Needs TREE with the pixel map (the output of `tree`): throws spt::Error(65) naming the stage
// to run first otherwise. Nodes run in parallel; the result is identical for any thread count.
void skeletonize_document(Document& doc, const SkeletonizeParams& params, int threads);

}  // namespace spt

#include "spt/skeletonize_stage.hpp"

#include <cmath>

#include "spt/cc_mask.hpp"
#include "spt/csr.hpp"
#include "spt/errors.hpp"
#include "spt/parallel.hpp"

namespace spt {

nlohmann::json skeletonize_params_json(const SkeletonizeParams& params) {
    return {{"saliency", params.saliency},
            {"importance_floor", params.importance_floor},
            {"min_fragment", params.min_fragment},
            {"fill_holes", params.fill_holes}};
}

void skeletonize_document(Document& doc, const SkeletonizeParams& params, int threads) {
    const std::size_t pixels = std::size_t(doc.width) * doc.height;
    SkeletonParams shape_params;
    shape_params.saliency = params.saliency;
    shape_params.importance_floor = params.importance_floor;
    shape_params.min_fragment_px = params.min_fragment * std::sqrt(double(pixels));
    // Thin (1-2 px) structures are all boundary: without their r ~ 0 pixels they would vanish.
    shape_params.keep_zero_radius = true;

    for (Channel& channel : doc.channels) {
        if (channel.tree.size() == 0 || channel.pixel_node.size() != pixels)
            fail(kExitData, "channel " + channel.name +
                                " has no tree pixel map: run `splinetree tree` first (skeletonize needs its output)");
        shape_params.eight_connected = channel.connectivity == 8;
        const SubtreeIndex index = build_subtree_index(channel.tree, channel.pixel_node);
        const std::size_t n = channel.tree.size();
        std::vector<BranchList> per_node(n);
        const int workers = resolve_threads(threads);
        std::vector<SkeletonScratch> scratch(static_cast<std::size_t>(workers));
        std::vector<CcMask> masks(static_cast<std::size_t>(workers));
        std::vector<std::vector<std::int32_t>> hole_scratch(static_cast<std::size_t>(workers));
        const std::size_t max_hole = std::size_t(params.fill_holes * double(pixels));
        // Node 0 (the root, the whole image at the lowest level) is painted as background and
        // needs no skeleton.
        parallel_for(n - 1, workers, [&](int w, std::size_t i) {
            const std::uint32_t node = std::uint32_t(i + 1);
            CcMask& mask = masks[std::size_t(w)];
            extract_cc_mask(channel.tree, index, doc.width, node, 1, mask);
            fill_small_holes(mask, max_hole, channel.connectivity, hole_scratch[std::size_t(w)]);
            const ShapeView view{mask.inside.data(), mask.width, mask.height, mask.origin_x, mask.origin_y};
            skeletonize_shape(view, shape_params, scratch[std::size_t(w)], per_node[node]);
        });

        Skeletons& skel = channel.skeletons;
        skel = {};
        skel.node_branch_offset.assign(n + 1, 0);
        skel.branch_point_offset.assign(1, 0);
        for (std::size_t node = 0; node < n; ++node) {
            const BranchList& b = per_node[node];
            append_csr_points(b.branch_point_offset, b.x, b.y, b.r, skel.branch_point_offset, skel.x, skel.y, skel.r);
            skel.node_branch_offset[node + 1] = std::uint32_t(skel.branch_point_offset.size() - 1);
        }
        channel.has_skeletons = true;
        // Splines fitted to an earlier skeleton no longer match: fit-splines makes new ones.
        channel.has_splines = false;
        channel.splines = {};
    }
    doc.meta["stages"]["skeletonize"] = skeletonize_params_json(params);
    if (doc.meta["stages"].contains("fit-splines")) doc.meta["stages"].erase("fit-splines");
}

}  // namespace spt

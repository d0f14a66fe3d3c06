// Per-node shape fidelity: encodes an image in memory, then compares every node's rebuilt
// shape (union of discs along its splines) with its CC. Prints a JSON summary.
// Usage: node_iou IMAGE [encode options...]
#include <algorithm>
#include <cstdlib>
#include <iostream>

#include "spt/cc_mask.hpp"
#include "spt/encode_stage.hpp"
#include "spt/fit_options.hpp"
#include "spt/pack_options.hpp"
#include "spt/render.hpp"
#include "spt/skeletonize_options.hpp"

int main(int argc, char** argv) {
    std::string input;
    spt::EncodeParams params = spt::encode_preset(spt::preset_from_argv(argc, argv));
    CLI::App app{"per-node IoU of rebuilt shapes"};
    app.add_option("image", input)->required();
    app.add_option("--preset", params.preset);
    spt::add_tree_options(app, params.tree);
    spt::add_skeletonize_options(app, params.skeletonize);
    spt::add_fit_options(app, params.fit);
    spt::add_pack_options(app, params.pack, false);
    bool skeleton_only = false;
    app.add_flag("--skeleton-only", skeleton_only, "Rebuild from the skeleton polylines, no spline fit");
    CLI11_PARSE(app, argc, argv);
    params.tree.params.lossless = true;  // keep the pixel map to compare with
    spt::Document doc;
    if (skeleton_only) {
        params.tree.resolve();
        const auto image = spt::read_image(input, params.tree.read);
        doc = spt::build_tree_document(image, params.tree.params, input, "", 0);
        spt::skeletonize_document(doc, params.skeletonize, 0);
        // Each branch as a degree-1 spline through its points: the polyline itself.
        spt::Channel& ch = doc.channels[0];
        ch.splines.node_spline_offset = ch.skeletons.node_branch_offset;
        ch.splines.spline_cp_offset = ch.skeletons.branch_point_offset;
        ch.splines.degree.assign(ch.skeletons.branch_point_offset.size() - 1, 1);
        for (std::size_t b = 0; b + 1 < ch.skeletons.branch_point_offset.size(); ++b)
            if (ch.skeletons.branch_point_offset[b + 1] - ch.skeletons.branch_point_offset[b] == 1) ch.splines.degree[b] = 0;
        ch.splines.x = ch.skeletons.x;
        ch.splines.y = ch.skeletons.y;
        ch.splines.r = ch.skeletons.r;
        ch.has_splines = true;
    } else {
        doc = spt::encode_image(input, params, 0);
    }
    const spt::Channel& c = doc.channels[0];
    const auto index = spt::build_subtree_index(c.tree, c.pixel_node);
    spt::CcMask cc;
    spt::RasterScratch scratch;
    spt::NodeMask shape;
    std::vector<double> ious;
    double weighted_inter = 0, weighted_union = 0;
    std::uint64_t missing = 0, extra = 0;
    for (std::uint32_t n = 1; n < c.tree.size(); ++n) {
        spt::extract_cc_mask(c.tree, index, doc.width, n, 0, cc);
        spt::rasterize_node(c.splines, n, int(doc.width), int(doc.height), scratch, shape);
        std::uint64_t inter = 0, uni = 0, cc_area = 0;
        for (int y = 0; y < cc.height; ++y)
            for (int x = 0; x < cc.width; ++x) {
                const bool a = cc.inside[std::size_t(y) * cc.width + x];
                cc_area += a;
                const bool b = shape.at(x + cc.origin_x, y + cc.origin_y);
                inter += a && b;
                missing += a && !b;
            }
        std::uint64_t shape_area = 0;
        for (auto v : shape.inside) shape_area += v;
        uni = cc_area + shape_area - inter;
        extra += shape_area - inter;
        ious.push_back(uni ? double(inter) / double(uni) : 1.0);
        if (std::getenv("NODE_IOU_LIST")) std::cerr << n << " " << cc_area << " " << ious.back() << "\n";
        weighted_inter += double(inter);
        weighted_union += double(uni);
    }
    std::vector<double> sorted = ious;
    std::sort(sorted.begin(), sorted.end());
    auto pct = [&](double q) { return sorted.empty() ? 1.0 : sorted[std::size_t(q * double(sorted.size() - 1))]; };
    std::size_t below98 = 0;
    for (double v : ious) below98 += v < 0.98;
    std::cout << nlohmann::json{{"nodes", ious.size()}, {"iou_p05", pct(0.05)}, {"iou_p50", pct(0.5)},
                                {"iou_min", pct(0.0)}, {"area_weighted_iou", weighted_inter / weighted_union},
                                {"nodes_below_0.98", below98}, {"missing_px", missing}, {"extra_px", extra}}
                     .dump()
              << "\n";
}

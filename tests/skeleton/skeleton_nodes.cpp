// Skeleton statistics on the real node shapes of an image (not a ctest): extracts every node's
// crop exactly as the skeletonize stage does (1-pixel margin, small holes filled), then times
// skeletonize_shape over all of them and rebuilds each node from its raw skeleton polylines.
// Usage: skeleton_nodes IMAGE [min_fragment_frac (0.05)] [reps (3)]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "spt/cc_mask.hpp"
#include "spt/encode_stage.hpp"
#include "spt/render.hpp"
#include "spt/skeleton.hpp"

using namespace spt;

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: skeleton_nodes IMAGE [min_fragment_frac] [reps]\n");
        return 2;
    }
    const double frac = argc > 2 ? std::atof(argv[2]) : 0.05;
    const int reps = argc > 3 ? std::atoi(argv[3]) : 3;
    EncodeParams params = encode_preset("paper");
    params.tree.params.lossless = true;
    params.tree.resolve();
    const auto image = read_image(argv[1], params.tree.read);
    Document doc = build_tree_document(image, params.tree.params, argv[1], "", 1);
    const Channel& ch = doc.channels[0];
    const std::size_t pixels = std::size_t(doc.width) * doc.height;
    const SubtreeIndex index = build_subtree_index(ch.tree, ch.pixel_node);
    std::vector<CcMask> masks(ch.tree.size());
    std::vector<std::int32_t> hole;
    double bbox_px = 0;
    for (std::uint32_t n = 1; n < ch.tree.size(); ++n) {
        extract_cc_mask(ch.tree, index, doc.width, n, 1, masks[n]);
        fill_small_holes(masks[n], std::size_t(params.skeletonize.fill_holes * double(pixels)), ch.connectivity, hole);
        bbox_px += double(masks[n].width) * masks[n].height;
    }
    SkeletonParams sp;
    sp.saliency = params.skeletonize.saliency;
    sp.importance_floor = params.skeletonize.importance_floor;
    sp.min_fragment_px = frac * std::sqrt(double(pixels));
    sp.keep_zero_radius = true;
    sp.eight_connected = ch.connectivity == 8;
    SkeletonScratch scratch;
    std::vector<BranchList> out(ch.tree.size());
    double best = 1e30;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        for (std::uint32_t n = 1; n < ch.tree.size(); ++n) {
            out[n].clear();
            const CcMask& m = masks[n];
            skeletonize_shape(ShapeView{m.inside.data(), m.width, m.height, m.origin_x, m.origin_y}, sp, scratch, out[n]);
        }
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::size_t branches = 0, points = 0, single = 0;
    std::vector<double> ious;
    double wi = 0, wu = 0;
    long missing = 0, extra = 0;
    RasterScratch rs;
    NodeMask nm;
    for (std::uint32_t n = 1; n < ch.tree.size(); ++n) {
        const BranchList& b = out[n];
        branches += b.branch_count();
        points += b.x.size();
        Splines s;
        s.node_spline_offset = {0, std::uint32_t(b.branch_count())};
        s.spline_cp_offset = b.branch_point_offset;
        for (std::size_t k = 0; k < b.branch_count(); ++k) {
            const bool one = b.branch_point_offset[k + 1] - b.branch_point_offset[k] == 1;
            s.degree.push_back(one || std::getenv("POINTS_ONLY") ? 0 : 1);
            single += one;
        }
        s.x = b.x;
        s.y = b.y;
        s.r = b.r;
        rasterize_node(s, 0, int(doc.width), int(doc.height), rs, nm);
        // Compare with the filled crop (what the skeleton sees).
        const CcMask& m = masks[n];
        long inter = 0, area = 0;
        for (int y = 0; y < m.height; ++y)
            for (int x = 0; x < m.width; ++x) {
                const bool a = m.inside[std::size_t(y) * m.width + x] != 0;
                area += a;
                inter += a && nm.at(x + m.origin_x, y + m.origin_y);
            }
        long sa = 0;
        for (auto v : nm.inside) sa += v;
        const long uni = area + sa - inter;
        ious.push_back(uni ? double(inter) / double(uni) : 1.0);
        if (std::getenv("NODES_LIST")) std::fprintf(stderr, "%u %ld %ld %ld %.4f %zu\n", n, area, area - inter, sa - inter, ious.back(), b.branch_count());
        missing += area - inter;
        extra += sa - inter;
        wi += double(inter);
        wu += double(uni);
    }
    std::sort(ious.begin(), ious.end());
    auto pct = [&](double q) { return ious[std::size_t(q * double(ious.size() - 1))]; };
    std::printf("nodes=%zu bbox-px=%.1fM time=%.1f ms %.1f Mpx/s  branches=%zu (single-point %zu) points=%zu  "
                "iou(filled) p05=%.3f p50=%.3f weighted=%.4f missing=%ld extra=%ld\n",
                ch.tree.size() - 1, bbox_px / 1e6, best * 1e3, bbox_px / best / 1e6, branches, single, points, pct(0.05),
                pct(0.5), wi / wu, missing, extra);
    return 0;
}

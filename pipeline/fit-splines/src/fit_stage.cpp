#include "spt/fit_stage.hpp"

#include <cmath>

#include "spt/csr.hpp"
#include "spt/errors.hpp"
#include "spt/parallel.hpp"

namespace spt {

nlohmann::json fit_params_json(const FitStageParams& params) {
    return {{"tolerance_px", params.tolerance_px},
            {"tolerance_diagonal", params.tolerance_diagonal},
            {"radius_tolerance_px", params.radius_tolerance_px},
            {"max_degree", params.max_degree},
            {"max_control_points", params.max_control_points},
            {"spill_allowance_px", params.spill_allowance_px}};
}

FitParams resolve_fit_params(const FitStageParams& params, std::uint32_t width, std::uint32_t height) {
    FitParams fit;
    const double diagonal = std::hypot(double(width), double(height));
    fit.tolerance_px = params.tolerance_px > 0 ? params.tolerance_px : params.tolerance_diagonal * diagonal;
    fit.radius_tolerance_px = params.radius_tolerance_px > 0 ? params.radius_tolerance_px : fit.tolerance_px;
    fit.max_degree = params.max_degree;
    fit.max_control_points = params.max_control_points;
    fit.spill_allowance_px = params.spill_allowance_px;
    return fit;
}

void fit_document(Document& doc, const FitStageParams& params, int threads) {
    const FitParams fit = resolve_fit_params(params, doc.width, doc.height);
    for (Channel& channel : doc.channels) {
        if (!channel.has_skeletons)
            fail(kExitData, "channel " + channel.name +
                                " has no skeletons: run `splinetree skeletonize` first (fit-splines needs SKEL)");
        const Skeletons& skel = channel.skeletons;
        const std::size_t n = channel.tree.size();
        std::vector<SplineList> per_node(n);
        const int workers = resolve_threads(threads);
        std::vector<FitScratch> scratch(static_cast<std::size_t>(workers));
        parallel_for(n, workers, [&](int w, std::size_t node) {
            for (std::uint32_t b = skel.node_branch_offset[node]; b < skel.node_branch_offset[node + 1]; ++b) {
                const std::uint32_t first = skel.branch_point_offset[b];
                const std::size_t count = skel.branch_point_offset[b + 1] - first;
                fit_branch(&skel.x[first], &skel.y[first], &skel.r[first], count, fit, scratch[std::size_t(w)],
                           per_node[node]);
            }
        });
        Splines& spl = channel.splines;
        spl = {};
        spl.node_spline_offset.assign(n + 1, 0);
        spl.spline_cp_offset.assign(1, 0);
        for (std::size_t node = 0; node < n; ++node) {
            const SplineList& s = per_node[node];
            spl.degree.insert(spl.degree.end(), s.degree.begin(), s.degree.end());
            append_csr_points(s.spline_cp_offset, s.x, s.y, s.r, spl.spline_cp_offset, spl.x, spl.y, spl.r);
            spl.node_spline_offset[node + 1] = std::uint32_t(spl.degree.size());
        }
        channel.has_splines = true;
    }
    doc.meta["stages"]["fit-splines"] = fit_params_json(params);
}

}  // namespace spt

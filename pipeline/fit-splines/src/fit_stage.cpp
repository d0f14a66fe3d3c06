#include "spt/fit_stage.hpp"

#include <cmath>
#include <cstring>
#include <unordered_map>

#include <xxhash.h>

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

namespace {

std::size_t branch_total(const Skeletons& skel) {
    return skel.branch_point_offset.empty() ? 0 : skel.branch_point_offset.size() - 1;
}

// For every branch, the first branch with the same samples (bit for bit). A node's full
// component and its parent's often share a skeleton branch far from where they differ (on the
// camera at the paper preset, most of them), and identical samples fit to identical splines.
std::vector<std::uint32_t> first_identical_branch(const Skeletons& skel, int workers) {
    const std::size_t count = branch_total(skel);
    std::vector<std::uint64_t> hash(count);
    parallel_for(count, workers, [&](int, std::size_t b) {
        const std::uint32_t p0 = skel.branch_point_offset[b], p1 = skel.branch_point_offset[b + 1];
        const std::size_t bytes = (p1 - p0) * sizeof(float);
        XXH64_hash_t h = XXH3_64bits_withSeed(skel.x.data() + p0, bytes, p1 - p0);
        h = XXH3_64bits_withSeed(skel.y.data() + p0, bytes, h);
        hash[b] = XXH3_64bits_withSeed(skel.r.data() + p0, bytes, h);
    });
    const auto same = [&](std::uint32_t a, std::uint32_t b) {
        const std::uint32_t a0 = skel.branch_point_offset[a], b0 = skel.branch_point_offset[b];
        const std::size_t len = skel.branch_point_offset[a + 1] - a0;
        if (len != skel.branch_point_offset[b + 1] - b0) return false;
        if (len == 0) return true;  // (memcmp wants valid pointers even for no bytes)
        const std::size_t bytes = len * sizeof(float);
        return std::memcmp(skel.x.data() + a0, skel.x.data() + b0, bytes) == 0 &&
               std::memcmp(skel.y.data() + a0, skel.y.data() + b0, bytes) == 0 &&
               std::memcmp(skel.r.data() + a0, skel.r.data() + b0, bytes) == 0;
    };
    std::vector<std::uint32_t> first(count);
    std::unordered_multimap<std::uint64_t, std::uint32_t> seen;
    seen.reserve(count);
    for (std::uint32_t b = 0; b < count; ++b) {
        first[b] = b;
        const auto [lo, hi] = seen.equal_range(hash[b]);
        for (auto it = lo; it != hi; ++it)
            if (same(it->second, b)) {
                first[b] = it->second;
                break;
            }
        if (first[b] == b) seen.emplace(hash[b], b);
    }
    return first;
}

}  // namespace

void fit_document(Document& doc, const FitStageParams& params, int threads) {
    const FitParams fit = resolve_fit_params(params, doc.width, doc.height);
    for (Channel& channel : doc.channels) {
        if (!channel.has_skeletons)
            fail(kExitData, "channel " + channel.name +
                                " has no skeletons: run `splinetree skeletonize` first (fit-splines needs SKEL)");
        const Skeletons& skel = channel.skeletons;
        const std::size_t n = channel.tree.size(), branches = branch_total(skel);
        const int workers = resolve_threads(threads);
        const std::vector<std::uint32_t> first_copy = first_identical_branch(skel, workers);
        // Branches, not nodes, are the work items: one big node's branches would otherwise run
        // on one core. Each worker appends to its own list; per branch, which list and where.
        std::vector<SplineList> per_worker(static_cast<std::size_t>(workers));
        std::vector<std::uint32_t> branch_worker(branches, 0), branch_begin(branches, 0), branch_end(branches, 0);
        std::vector<FitScratch> scratch(static_cast<std::size_t>(workers));
        parallel_for(
            branches, workers,
            [&](int w, std::size_t b) {
                if (first_copy[b] != b) return;  // fitted once, at its first copy
                SplineList& out = per_worker[std::size_t(w)];
                branch_worker[b] = std::uint32_t(w);
                branch_begin[b] = std::uint32_t(out.size());
                const std::uint32_t first = skel.branch_point_offset[b];
                const std::size_t count = skel.branch_point_offset[b + 1] - first;
                fit_branch(skel.x.data() + first, skel.y.data() + first, skel.r.data() + first, count, fit,
                           scratch[std::size_t(w)], out);
                branch_end[b] = std::uint32_t(out.size());
            },
            16);
        // Every node's branches in order, each from the list that fitted it: the same splines
        // (fit_branch is a pure function of the samples) whatever the thread count.
        Splines& spl = channel.splines;
        spl = {};
        spl.node_spline_offset.assign(n + 1, 0);
        spl.spline_cp_offset.assign(1, 0);
        for (std::size_t node = 0; node < n; ++node) {
            for (std::uint32_t b = skel.node_branch_offset[node]; b < skel.node_branch_offset[node + 1]; ++b) {
                const std::uint32_t src = first_copy[b];
                const SplineList& s = per_worker[branch_worker[src]];
                for (std::uint32_t k = branch_begin[src]; k < branch_end[src]; ++k) {
                    spl.degree.push_back(s.degree[k]);
                    const std::uint32_t c0 = s.spline_cp_offset[k], c1 = s.spline_cp_offset[k + 1];
                    spl.x.insert(spl.x.end(), s.x.begin() + c0, s.x.begin() + c1);
                    spl.y.insert(spl.y.end(), s.y.begin() + c0, s.y.begin() + c1);
                    spl.r.insert(spl.r.end(), s.r.begin() + c0, s.r.begin() + c1);
                    spl.spline_cp_offset.push_back(std::uint32_t(spl.x.size()));
                }
            }
            spl.node_spline_offset[node + 1] = std::uint32_t(spl.degree.size());
        }
        channel.has_splines = true;
    }
    // New splines are off the packing grid: a packed container fitted again is stored as floats
    // until `pack` quantizes it (radii down). Written packed, its radii were rounded to the
    // nearest step, and pack then had nothing left to round down: discs grew by up to a step.
    doc.packed = false;
    doc.meta["stages"]["fit-splines"] = fit_params_json(params);
}

}  // namespace spt

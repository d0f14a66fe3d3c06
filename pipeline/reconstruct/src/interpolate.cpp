// SDMD-style smooth-gradient interpolation between consecutive levels (reference notes §2.4).
//
// Let L_0, L_1, ... be the distinct levels of the flat (painter's) render in painting order
// (ascending for a max-tree, descending for a min-tree). A pixel of rank k lies in the band
// between the contour of {rank >= k} and that of {rank > k}. With d_lo its Euclidean distance to
// the nearest pixel of lower rank (for k = 0: to outside the image) and d_hi to the nearest pixel
// of higher rank, its value is b_lo + (b_hi - b_lo) * d_lo / (d_lo + d_hi), where
// b_lo = (L_{k-1} + L_k) / 2 (L_0 for k = 0) and b_hi = (L_k + L_{k+1}) / 2. The top rank ramps
// from b_lo to its own level over kTopRampPx pixels. Cost: two exact EDTs per distinct level.
#include <algorithm>
#include <cmath>
#include <limits>

#include "spt/parallel.hpp"
#include "spt/render.hpp"

namespace spt::detail {

namespace {

constexpr double kInf = 1e20;
constexpr double kTopRampPx = 8.0;

// 1-D squared distance transform of f (Felzenszwalb & Huttenlocher), n >= 1.
void edt_1d(const double* f, int n, double* d, int* v, double* z) {
    int k = 0;
    v[0] = 0;
    z[0] = -kInf;
    z[1] = kInf;
    for (int q = 1; q < n; ++q) {
        double s;
        for (;;) {
            const int p = v[k];
            s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * q - 2.0 * p);
            if (s <= z[k] && k > 0) {
                --k;
                continue;
            }
            break;
        }
        if (s <= z[k]) {  // k == 0 and the new parabola dominates everywhere
            v[0] = q;
            z[0] = -kInf;
            z[1] = kInf;
            continue;
        }
        ++k;
        v[k] = q;
        z[k] = s;
        z[k + 1] = kInf;
    }
    k = 0;
    for (int q = 0; q < n; ++q) {
        while (z[k + 1] < q) ++k;
        const double dq = double(q) - v[k];
        d[q] = dq * dq + f[v[k]];
    }
}

struct EdtScratch {
    std::vector<double> grid, col_in, col_out, z;
    std::vector<int> v;
};

// Squared distance to the nearest target pixel, evaluated on rows [y0, y1). `is_target(p)`.
template <class Target>
void edt_2d(int w, int h, int y0, int y1, Target&& is_target, EdtScratch& s) {
    const int m = std::max(w, h);
    s.grid.assign(static_cast<std::size_t>(w) * h, 0.0);
    s.col_in.resize(static_cast<std::size_t>(m));
    s.col_out.resize(static_cast<std::size_t>(m));
    s.v.resize(static_cast<std::size_t>(m));
    s.z.resize(static_cast<std::size_t>(m) + 1);
    for (int x = 0; x < w; ++x) {
        for (int y = 0; y < h; ++y) s.col_in[y] = is_target(static_cast<std::size_t>(y) * w + x) ? 0.0 : kInf;
        edt_1d(s.col_in.data(), h, s.col_out.data(), s.v.data(), s.z.data());
        for (int y = y0; y < y1; ++y) s.grid[static_cast<std::size_t>(y) * w + x] = s.col_out[y];
    }
    for (int y = y0; y < y1; ++y) {
        double* row = s.grid.data() + static_cast<std::size_t>(y) * w;
        std::copy_n(row, w, s.col_in.data());
        edt_1d(s.col_in.data(), w, row, s.v.data(), s.z.data());
    }
}

}  // namespace

std::vector<std::uint16_t> render_interpolated(const Channel& ch, int w, int h,
                                               const std::vector<std::uint16_t>& flat,
                                               const RenderOptions& options) {
    if (w == 0 || h == 0) return flat;
    std::vector<std::uint8_t> present(65536, 0);
    for (std::uint16_t v : flat) present[v] = 1;
    std::vector<std::uint16_t> levels;
    for (int l = 0; l < 65536; ++l)
        if (present[l] != 0) levels.push_back(static_cast<std::uint16_t>(l));
    if (ch.kind == TreeKind::Min) std::reverse(levels.begin(), levels.end());
    const int K = static_cast<int>(levels.size());
    if (K <= 1) return flat;
    std::vector<std::int32_t> rank_of(65536, -1);
    for (int k = 0; k < K; ++k) rank_of[levels[k]] = k;
    std::vector<std::int32_t> rank(flat.size());
    std::vector<int> ymin(K, h), ymax(K, -1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t p = static_cast<std::size_t>(y) * w + x;
            const int k = rank_of[flat[p]];
            rank[p] = k;
            ymin[k] = std::min(ymin[k], y);
            ymax[k] = std::max(ymax[k], y);
        }
    std::vector<std::uint16_t> out(flat);
    const int threads = std::min(resolve_threads(options.threads), 16);
    std::vector<EdtScratch> lo_s(static_cast<std::size_t>(threads)), hi_s(static_cast<std::size_t>(threads));
    parallel_for(static_cast<std::size_t>(K), threads, [&](int worker, std::size_t ks) {
        const int k = static_cast<int>(ks);
        const int y0 = ymin[k], y1 = ymax[k] + 1;
        EdtScratch& lo = lo_s[static_cast<std::size_t>(worker)];
        EdtScratch& hi = hi_s[static_cast<std::size_t>(worker)];
        if (k > 0) edt_2d(w, h, y0, y1, [&](std::size_t p) { return rank[p] < k; }, lo);
        if (k < K - 1) edt_2d(w, h, y0, y1, [&](std::size_t p) { return rank[p] > k; }, hi);
        const double Lk = levels[k];
        const double b_lo = k > 0 ? 0.5 * (double(levels[k - 1]) + Lk) : Lk;
        const double b_hi = k < K - 1 ? 0.5 * (Lk + double(levels[k + 1])) : Lk;
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t p = static_cast<std::size_t>(y) * w + x;
                if (rank[p] != k) continue;
                const double d_lo = k > 0 ? std::sqrt(lo.grid[p])
                                          : double(std::min(std::min(x + 1, y + 1), std::min(w - x, h - y)));
                double v;
                if (k < K - 1) {
                    const double d_hi = std::sqrt(hi.grid[p]);
                    v = b_lo + (b_hi - b_lo) * (d_lo / (d_lo + d_hi));
                } else {
                    v = b_lo + (Lk - b_lo) * std::min(1.0, d_lo / kTopRampPx);
                }
                out[p] = static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L));
            }
    });
    return out;
}

}  // namespace spt::detail

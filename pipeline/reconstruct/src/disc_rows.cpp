// The common case of a disc's rows, four rows per step with AVX2 (see raster_core.hpp).
#include <immintrin.h>

#include <atomic>

#include "raster_core.hpp"

namespace spt::detail {
namespace {

std::atomic<bool> g_simd_allowed{true};

bool cpu_has_avx2() {
    static const bool has = __builtin_cpu_supports("avx2") != 0;
    return has;
}

// Per row the same quantities as the scalar path: dy = (py - y), h2 = R2 - dy^2 (no row when
// negative), h = sqrt(h2), and fast_span's decision (ceil and floor are exact here, so no
// truncation range check). A decided row whose span touches its row's current span, or finds
// it empty, takes the min/max merge: all the scalar path would do with it. Decided rows that
// the clip empties are done; the rest go back to the caller.
__attribute__((target("avx2"))) int merge_rows_avx2(const DiscRows& d, double* cur_l, double* cur_r,
                                                    std::int32_t* special, bool& any) {
    const __m256d vx = _mm256_set1_pd(d.x), vy = _mm256_set1_pd(d.y), vR2 = _mm256_set1_pd(d.R2);
    const __m256d veps = _mm256_set1_pd(d.eps);
    // Clip columns relative to bx0 (small integers: exact).
    const __m256d vbx0 = _mm256_set1_pd(d.lo), vlo = _mm256_setzero_pd(), vhi = _mm256_set1_pd(d.hi - d.lo);
    const __m256d vyl = _mm256_set1_pd(d.yl), vyh = _mm256_set1_pd(d.yh);
    const __m256d lane = _mm256_set_pd(3.0, 2.0, 1.0, 0.0), one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
    const __m256d hmin = _mm256_set1_pd(0.01);
    int ns = 0;
    __m256d ok_any = zero;
    // Groups of four rows aligned to the bbox (j % 4 == 0): every load of a group's spans then
    // matches the store of the previous disc's same group exactly (store forwarding works).
    for (int py = d.yl - ((d.yl - d.by0) & 3); py <= d.yh; py += 4) {
        const __m256d row = _mm256_add_pd(_mm256_set1_pd(static_cast<double>(py)), lane);
        const __m256d dy = _mm256_sub_pd(row, vy);
        const __m256d h2 = _mm256_sub_pd(vR2, _mm256_mul_pd(dy, dy));
        const __m256d h = _mm256_sqrt_pd(_mm256_max_pd(h2, zero));
        const __m256d tl = _mm256_sub_pd(vx, h), tr = _mm256_add_pd(vx, h);
        const __m256d cl = _mm256_ceil_pd(tl), fr = _mm256_floor_pd(tr);
        const __m256d margin =
            _mm256_min_pd(_mm256_min_pd(_mm256_sub_pd(cl, tl), _mm256_sub_pd(tl, _mm256_sub_pd(cl, one))),
                          _mm256_min_pd(_mm256_sub_pd(tr, fr), _mm256_sub_pd(_mm256_add_pd(fr, one), tr)));
        const __m256d live = _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(row, vyl, _CMP_GE_OQ), _mm256_cmp_pd(row, vyh, _CMP_LE_OQ)),
                                           _mm256_cmp_pd(h2, zero, _CMP_GE_OQ));
        const __m256d decided = _mm256_and_pd(_mm256_cmp_pd(h, hmin, _CMP_GE_OQ), _mm256_cmp_pd(margin, veps, _CMP_GT_OQ));
        const __m256d lc = _mm256_max_pd(_mm256_sub_pd(cl, vbx0), vlo), rc = _mm256_min_pd(_mm256_sub_pd(fr, vbx0), vhi);
        const __m256d nonempty = _mm256_cmp_pd(lc, rc, _CMP_LE_OQ);
        const std::size_t j = static_cast<std::size_t>(py - d.by0);
        const __m256d l = _mm256_loadu_pd(cur_l + j), r = _mm256_loadu_pd(cur_r + j);
        // Touching: lc <= r + 1 and rc >= l - 1; an empty current span has l > r.
        const __m256d joins = _mm256_or_pd(
            _mm256_and_pd(_mm256_cmp_pd(lc, _mm256_add_pd(r, one), _CMP_LE_OQ), _mm256_cmp_pd(rc, _mm256_sub_pd(l, one), _CMP_GE_OQ)),
            _mm256_cmp_pd(l, r, _CMP_GT_OQ));
        const __m256d done = _mm256_and_pd(live, decided);
        const __m256d ok = _mm256_and_pd(done, _mm256_and_pd(nonempty, joins));
        _mm256_storeu_pd(cur_l + j, _mm256_blendv_pd(l, _mm256_min_pd(l, lc), ok));
        _mm256_storeu_pd(cur_r + j, _mm256_blendv_pd(r, _mm256_max_pd(r, rc), ok));
        ok_any = _mm256_or_pd(ok_any, ok);
        // Back to the caller: live rows that are undecided, or decided, non-empty and apart.
        const int back = _mm256_movemask_pd(_mm256_andnot_pd(_mm256_and_pd(done, _mm256_andnot_pd(nonempty, live)),
                                                             _mm256_andnot_pd(ok, live)));
        // Written without a branch: a group with rows to hand back is too irregular to predict.
        for (int k = 0; k < 4; ++k) {
            special[ns] = py + k;
            ns += (back >> k) & 1;
        }
    }
    any = any || _mm256_movemask_pd(ok_any) != 0;
    return ns;
}

}  // namespace

int merge_disc_rows(const DiscRows& d, double* cur_l, double* cur_r, std::int32_t* special,
                    bool& any) {
    if (simd_rows_active()) return merge_rows_avx2(d, cur_l, cur_r, special, any);
    int ns = 0;
    for (int py = d.yl; py <= d.yh; ++py) special[ns++] = py;
    return ns;
}

}  // namespace spt::detail

namespace spt {

void use_simd_rows(bool enabled) { detail::g_simd_allowed.store(enabled, std::memory_order_relaxed); }
bool simd_rows_active() { return detail::g_simd_allowed.load(std::memory_order_relaxed) && detail::cpu_has_avx2(); }

}  // namespace spt

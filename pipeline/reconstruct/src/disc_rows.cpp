// The common case of a disc's rows, four rows per step with AVX2 or eight with AVX-512 (see
// raster_core.hpp).
#include <immintrin.h>

#include <atomic>

#include "raster_core.hpp"

namespace spt::detail {
namespace {

RowKernel detect_row_kernel() {
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq"))
        return RowKernel::Avx512;
    if (__builtin_cpu_supports("avx2")) return RowKernel::Avx2;
    return RowKernel::Scalar;
}

const RowKernel g_best_kernel = detect_row_kernel();
std::atomic<RowKernel> g_kernel{g_best_kernel};

// For each 4-bit mask, _mm_shuffle_epi8 indices that pack the masked 32-bit lanes to the front.
struct PackLanes {
    alignas(16) std::uint8_t idx[16][16];
    constexpr PackLanes() : idx{} {
        for (int m = 0; m < 16; ++m) {
            int out = 0;
            for (int k = 0; k < 4; ++k)
                if ((m >> k) & 1) {
                    for (int b = 0; b < 4; ++b) idx[m][4 * out + b] = static_cast<std::uint8_t>(4 * k + b);
                    ++out;
                }
            for (; out < 4; ++out)
                for (int b = 0; b < 4; ++b) idx[m][4 * out + b] = 0x80;  // zero
        }
    }
};
constexpr PackLanes kPackLanes;

// A disc's constants for chords_avx2 (columns relative to lo).
struct DiscConsts256 {
    __m256d x, y, R2, half_eps, hi;
};
__attribute__((target("avx2"), always_inline)) inline DiscConsts256 disc_consts_avx2(double x, double y, double R2,
                                                                                     double eps, double lo, double hi) {
    return {_mm256_set1_pd(x - lo), _mm256_set1_pd(y), _mm256_set1_pd(R2), _mm256_set1_pd(0.5 - eps),
            _mm256_set1_pd(hi - lo)};
}

// Four rows' chords: in_disc (all-ones lanes) where h2 = R2 - dy^2 >= 0, [lc, rc] the clipped
// spans relative to lo, `decided` where truncation is exact (see merge_rows_avx2).
struct Chords256 {
    __m256d lc, rc, in_disc, decided;
};
__attribute__((target("avx2"), always_inline)) inline Chords256 chords_avx2(__m256d row, const DiscConsts256& d) {
    const __m256d zero = _mm256_setzero_pd(), half = _mm256_set1_pd(0.5), sign = _mm256_set1_pd(-0.0);
    const __m256d dy = _mm256_sub_pd(row, d.y);
    const __m256d h2 = _mm256_sub_pd(d.R2, _mm256_mul_pd(dy, dy));
    const __m256d h = _mm256_sqrt_pd(_mm256_max_pd(h2, zero));
    const __m256d tl = _mm256_sub_pd(d.x, h), tr = _mm256_add_pd(d.x, h);
    const __m256d cl = _mm256_ceil_pd(tl), fr = _mm256_floor_pd(tr);
    const __m256d off = _mm256_max_pd(_mm256_andnot_pd(sign, _mm256_sub_pd(_mm256_sub_pd(cl, tl), half)),
                                      _mm256_andnot_pd(sign, _mm256_sub_pd(_mm256_sub_pd(tr, fr), half)));
    const __m256d decided = _mm256_and_pd(_mm256_cmp_pd(h, _mm256_set1_pd(0.01), _CMP_GE_OQ),
                                          _mm256_cmp_pd(off, d.half_eps, _CMP_LT_OQ));
    return {_mm256_max_pd(cl, zero), _mm256_min_pd(fr, d.hi), _mm256_cmp_pd(h2, zero, _CMP_GE_OQ), decided};
}

// Per row the quantities of the scalar path: dy = (py - y), h2 = R2 - dy^2 (no row when
// negative), h = sqrt(h2), and fast_span's decision: the chord ends x - h and x + h (here
// relative to bx0, which is exact: bx0 is an integer near x) must lie farther than eps from
// an integer, that is |frac - 1/2| < 1/2 - eps for both ends (ceil and floor are exact here, so
// there is no truncation range check). A decided row whose span touches its row's current
// span, or finds it empty, takes the min/max merge: all the scalar path would do with it.
// A decided row apart from its current span replaces it, the old span going to `aside` (both
// spans are then final or merged later, as in the scalar path). Decided rows that the clip
// empties are done; the undecided ones go back to the caller.
__attribute__((target("avx2,popcnt"))) int merge_rows_avx2(const DiscRows& d, double* cur_l, double* cur_r,
                                                    std::int32_t* special, AsideSpans& aside, bool& any) {
    const DiscConsts256 disc = disc_consts_avx2(d.x, d.y, d.R2, d.eps, d.lo, d.hi);  // columns relative to bx0
    const __m256d vyh = _mm256_set1_pd(d.yh);
    const __m256d one = _mm256_set1_pd(1.0), four = _mm256_set1_pd(4.0), zero = _mm256_setzero_pd();
    int ns = 0;
    __m256d ok_any = zero;
    // Groups of four rows aligned to the bbox (j % 4 == 0): every load of a group's spans then
    // matches the store of the previous disc's same group exactly (store forwarding works).
    // Rows from the aligned start up to yh are bbox rows; a row is live when the disc reaches it
    // (yl..yh is a superset of the disc's rows in the bbox).
    int py = d.yl - ((d.yl - d.by0) & 3);
    __m256d row = _mm256_add_pd(_mm256_set1_pd(static_cast<double>(py)), _mm256_set_pd(3.0, 2.0, 1.0, 0.0));
    __m128i rows = _mm_add_epi32(_mm_set1_epi32(py), _mm_set_epi32(3, 2, 1, 0));
    const __m128i four_i = _mm_set1_epi32(4), by0 = _mm_set1_epi32(d.by0);
    std::int32_t* aside_j = aside.j.data() + aside.count;
    std::int32_t* aside_l = aside.l.data() + aside.count;
    std::int32_t* aside_r = aside.r.data() + aside.count;
    int na = 0;
    for (; py <= d.yh; py += 4) {
        const Chords256 c = chords_avx2(row, disc);
        const __m256d live = _mm256_and_pd(_mm256_cmp_pd(row, vyh, _CMP_LE_OQ), c.in_disc);
        const __m256d decided = c.decided, lc = c.lc, rc = c.rc;
        const __m256d nonempty = _mm256_cmp_pd(lc, rc, _CMP_LE_OQ);
        const std::size_t j = static_cast<std::size_t>(py - d.by0);
        const __m256d l = _mm256_loadu_pd(cur_l + j), r = _mm256_loadu_pd(cur_r + j);
        // Touching: lc <= r + 1 and rc >= l - 1; an empty current span has l > r.
        const __m256d joins = _mm256_or_pd(
            _mm256_and_pd(_mm256_cmp_pd(lc, _mm256_add_pd(r, one), _CMP_LE_OQ), _mm256_cmp_pd(rc, _mm256_sub_pd(l, one), _CMP_GE_OQ)),
            _mm256_cmp_pd(l, r, _CMP_GT_OQ));
        const __m256d done = _mm256_and_pd(live, decided);
        const __m256d filled = _mm256_and_pd(done, nonempty);
        const __m256d ok = _mm256_and_pd(filled, joins);
        const __m256d apart = _mm256_andnot_pd(joins, filled);
        // Set aside the current spans of the rows apart (packed without a branch: a group with
        // such rows is too irregular to predict), then merge or replace.
        const int apart_bits = _mm256_movemask_pd(apart);
        const __m128i pick = _mm_load_si128(reinterpret_cast<const __m128i*>(kPackLanes.idx[apart_bits]));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(aside_j + na), _mm_shuffle_epi8(_mm_sub_epi32(rows, by0), pick));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(aside_l + na), _mm_shuffle_epi8(_mm256_cvtpd_epi32(l), pick));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(aside_r + na), _mm_shuffle_epi8(_mm256_cvtpd_epi32(r), pick));
        na += _mm_popcnt_u32(static_cast<unsigned>(apart_bits));
        _mm256_storeu_pd(cur_l + j, _mm256_blendv_pd(_mm256_blendv_pd(l, _mm256_min_pd(l, lc), ok), lc, apart));
        _mm256_storeu_pd(cur_r + j, _mm256_blendv_pd(_mm256_blendv_pd(r, _mm256_max_pd(r, rc), ok), rc, apart));
        ok_any = _mm256_or_pd(ok_any, filled);
        // Back to the caller: the live rows that are undecided.
        const int back = _mm256_movemask_pd(_mm256_andnot_pd(done, live));
        const __m128i packed = _mm_shuffle_epi8(rows, _mm_load_si128(reinterpret_cast<const __m128i*>(kPackLanes.idx[back])));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(special + ns), packed);
        ns += _mm_popcnt_u32(static_cast<unsigned>(back));
        row = _mm256_add_pd(row, four);
        rows = _mm_add_epi32(rows, four_i);
    }
    aside.count += static_cast<std::size_t>(na);
    any = any || _mm256_movemask_pd(ok_any) != 0;
    return ns;
}

// GCC 12's AVX-512 headers trip -Wmaybe-uninitialized on their own _mm512_undefined_pd.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// A disc's constants for chords_avx512 (columns relative to lo).
struct DiscConsts512 {
    __m512d x, y, R2, half_eps, hi;
};
__attribute__((target("avx512f,avx512vl,avx512dq"), always_inline)) inline DiscConsts512 disc_consts_avx512(
    double x, double y, double R2, double eps, double lo, double hi) {
    return {_mm512_set1_pd(x - lo), _mm512_set1_pd(y), _mm512_set1_pd(R2), _mm512_set1_pd(0.5 - eps),
            _mm512_set1_pd(hi - lo)};
}

// Eight rows' chords (rows in `row`): h2 = R2 - dy^2 >= 0 marks the rows in the disc, [lc, rc]
// their clipped spans relative to lo, and `decided` the rows whose chord ends lie farther than
// eps from an integer (fast_span's test, see merge_rows_avx2), where truncation is exact.
struct Chords512 {
    __m512d lc, rc;
    __mmask8 in_disc, decided;
};
__attribute__((target("avx512f,avx512vl,avx512dq"), always_inline)) inline Chords512 chords_avx512(
    __m512d row, const DiscConsts512& d) {
    const __m512d zero = _mm512_setzero_pd(), half = _mm512_set1_pd(0.5);
    const __m512d dy = _mm512_sub_pd(row, d.y);
    const __m512d h2 = _mm512_sub_pd(d.R2, _mm512_mul_pd(dy, dy));
    const __m512d h = _mm512_sqrt_pd(_mm512_max_pd(h2, zero));
    const __m512d tl = _mm512_sub_pd(d.x, h), tr = _mm512_add_pd(d.x, h);
    const __m512d cl = _mm512_roundscale_pd(tl, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC);
    const __m512d fr = _mm512_roundscale_pd(tr, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512d off = _mm512_max_pd(_mm512_abs_pd(_mm512_sub_pd(_mm512_sub_pd(cl, tl), half)),
                                      _mm512_abs_pd(_mm512_sub_pd(_mm512_sub_pd(tr, fr), half)));
    const __mmask8 decided = _mm512_cmp_pd_mask(h, _mm512_set1_pd(0.01), _CMP_GE_OQ) &
                             _mm512_cmp_pd_mask(off, d.half_eps, _CMP_LT_OQ);
    return {_mm512_max_pd(cl, zero), _mm512_min_pd(fr, d.hi), _mm512_cmp_pd_mask(h2, zero, _CMP_GE_OQ), decided};
}

// The same as merge_rows_avx2, eight rows per group with AVX-512 mask registers.
__attribute__((target("avx512f,avx512vl,avx512dq,popcnt"))) int merge_rows_avx512(const DiscRows& d, double* cur_l,
                                                                                    double* cur_r, std::int32_t* special,
                                                                                    AsideSpans& aside, bool& any) {
    const DiscConsts512 disc = disc_consts_avx512(d.x, d.y, d.R2, d.eps, d.lo, d.hi);
    const __m512d vyh = _mm512_set1_pd(d.yh);
    const __m512d one = _mm512_set1_pd(1.0), eight = _mm512_set1_pd(8.0);
    int ns = 0;
    __mmask8 ok_any = 0;
    int py = d.yl - ((d.yl - d.by0) & 7);
    __m512d row = _mm512_add_pd(_mm512_set1_pd(static_cast<double>(py)), _mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0));
    __m256i rows = _mm256_add_epi32(_mm256_set1_epi32(py), _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0));
    const __m256i eight_i = _mm256_set1_epi32(8), by0 = _mm256_set1_epi32(d.by0);
    std::int32_t* aside_j = aside.j.data() + aside.count;
    std::int32_t* aside_l = aside.l.data() + aside.count;
    std::int32_t* aside_r = aside.r.data() + aside.count;
    int na = 0;
    for (; py <= d.yh; py += 8) {
        const Chords512 c = chords_avx512(row, disc);
        const __m512d lc = c.lc, rc = c.rc;
        const __mmask8 live = _mm512_cmp_pd_mask(row, vyh, _CMP_LE_OQ) & c.in_disc;
        const __mmask8 decided = c.decided;
        const __mmask8 nonempty = _mm512_cmp_pd_mask(lc, rc, _CMP_LE_OQ);
        const std::size_t j = static_cast<std::size_t>(py - d.by0);
        const __m512d l = _mm512_loadu_pd(cur_l + j), r = _mm512_loadu_pd(cur_r + j);
        const __mmask8 joins = (_mm512_cmp_pd_mask(lc, _mm512_add_pd(r, one), _CMP_LE_OQ) &
                                _mm512_cmp_pd_mask(rc, _mm512_sub_pd(l, one), _CMP_GE_OQ)) |
                               _mm512_cmp_pd_mask(l, r, _CMP_GT_OQ);
        const __mmask8 done = live & decided;
        const __mmask8 filled = done & nonempty;
        const __mmask8 ok = filled & joins;
        const __mmask8 apart = static_cast<__mmask8>(filled & ~joins);
        // Compressed in a register and stored whole (callers leave room for the eight lanes): a
        // compressing store to memory is microcoded on AMD's Zen cores, 5% of the render.
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(aside_j + na), _mm256_maskz_compress_epi32(apart, _mm256_sub_epi32(rows, by0)));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(aside_l + na), _mm256_maskz_compress_epi32(apart, _mm512_cvtpd_epi32(l)));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(aside_r + na), _mm256_maskz_compress_epi32(apart, _mm512_cvtpd_epi32(r)));
        na += _mm_popcnt_u32(apart);
        _mm512_storeu_pd(cur_l + j, _mm512_mask_mov_pd(_mm512_mask_min_pd(l, ok, l, lc), apart, lc));
        _mm512_storeu_pd(cur_r + j, _mm512_mask_mov_pd(_mm512_mask_max_pd(r, ok, r, rc), apart, rc));
        ok_any |= filled;
        const __mmask8 back = static_cast<__mmask8>(live & ~done);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(special + ns), _mm256_maskz_compress_epi32(back, rows));
        ns += _mm_popcnt_u32(back);
        row = _mm512_add_pd(row, eight);
        rows = _mm256_add_epi32(rows, eight_i);
    }
    aside.count += static_cast<std::size_t>(na);
    any = any || ok_any != 0;
    return ns;
}
#pragma GCC diagnostic pop


// The exact span of one row (the scalar path of every kernel), relative to d.lo; empty: l > r.
void exact_row_span(const DiscSpan& d, int py, std::int32_t& l, std::int32_t& r) {
    l = 1;
    r = 0;
    const double dy = static_cast<double>(py) - d.y;
    const double dy2 = dy * dy;
    if (dy2 > d.R2) return;
    const int lo = static_cast<int>(d.lo), hi = static_cast<int>(d.hi);
    int xl, xr;
    if (!fast_span(d.x, std::sqrt(d.R2 - dy2), d.eps, lo, hi, xl, xr)) {
        if (!row_span(d.x, dy2, d.R2, lo, hi, xl, xr)) return;
    } else if (xl > xr) {
        return;
    }
    l = xl - lo;
    r = xr - lo;
}

void disc_spans_scalar(const DiscSpan& d, std::int32_t* l, std::int32_t* r) {
    for (int py = d.yl; py <= d.yh; ++py) exact_row_span(d, py, l[py - d.yl], r[py - d.yl]);
}

__attribute__((target("avx2"))) void disc_spans_avx2(const DiscSpan& d, std::int32_t* l, std::int32_t* r) {
    const DiscConsts256 disc = disc_consts_avx2(d.x, d.y, d.R2, d.eps, d.lo, d.hi);
    const __m256d four = _mm256_set1_pd(4.0);
    const __m128i one_i = _mm_set1_epi32(1), zero_i = _mm_setzero_si128();
    __m256d row = _mm256_add_pd(_mm256_set1_pd(static_cast<double>(d.yl)), _mm256_set_pd(3.0, 2.0, 1.0, 0.0));
    for (int k = 0; d.yl + k <= d.yh; k += 4) {
        const Chords256 c = chords_avx2(row, disc);
        const __m256d live = c.in_disc, decided = c.decided, lc = c.lc, rc = c.rc;
        const __m256d filled = _mm256_and_pd(live, decided);
        const __m128i keep = _mm256_cvtpd_epi32(filled);  // all-ones lanes where filled (-NaN -> INT_MIN)
        const __m128i fill_mask = _mm_cmpeq_epi32(_mm_srai_epi32(keep, 31), _mm_set1_epi32(-1));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(l + k), _mm_blendv_epi8(one_i, _mm256_cvtpd_epi32(lc), fill_mask));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(r + k), _mm_blendv_epi8(zero_i, _mm256_cvtpd_epi32(rc), fill_mask));
        for (unsigned back = static_cast<unsigned>(_mm256_movemask_pd(_mm256_andnot_pd(decided, live))); back != 0;
             back &= back - 1) {
            const int t = __builtin_ctz(back);
            if (d.yl + k + t <= d.yh) exact_row_span(d, d.yl + k + t, l[k + t], r[k + t]);
        }
        row = _mm256_add_pd(row, four);
    }
}

void give(std::uint32_t* keys, std::uint64_t fresh, std::uint32_t key) {
    for (; fresh != 0; fresh &= fresh - 1) keys[__builtin_ctzll(fresh)] = key;
}

// Row j's span [l, r] (clip-relative, l <= r), word by word.
void paint_row(const CoverageView& cov, std::size_t j, int l, int r, std::uint32_t key) {
    std::uint32_t* keys = cov.keys + j * cov.key_stride;
    const int wa = l >> 6, wb = r >> 6;
    for (int w = wa; w <= wb; ++w) {
        std::uint64_t m = ~std::uint64_t{0};
        if (w == wa) m &= ~std::uint64_t{0} << (l & 63);
        if (w == wb) m &= ~std::uint64_t{0} >> (63 - (r & 63));
        std::uint64_t& bits = cov.bits[static_cast<std::size_t>(w) * cov.col_stride + j];
        const std::uint64_t fresh = m & ~bits;
        bits |= fresh;
        give(keys + 64 * w, fresh, key);
    }
}

// The scalar and AVX2 painters: the spans first, then row by row.
template <class Spans>
void paint_disc_by_rows(const DiscSpan& d, const CoverageView& cov, std::uint32_t key, Spans&& spans) {
    thread_local std::vector<std::int32_t> l, r;
    const std::size_t rows = static_cast<std::size_t>(d.yh - d.yl + 1);
    if (l.size() < rows + kRowPad) {
        l.resize(2 * rows + kRowPad);
        r.resize(2 * rows + kRowPad);
    }
    spans(d, l.data(), r.data());
    for (std::size_t k = 0; k < rows; ++k)
        if (l[k] <= r[k]) paint_row(cov, static_cast<std::size_t>(d.yl - cov.y0) + k, l[k], r[k], key);
}

// Eight rows per step, fused: chords_avx512, then per 64-pixel column word the eight rows'
// coverage words (contiguous in the column-major bitmap) tested against the rows' span bits in
// one register. Rows with fresh pixels are rare (2% on the camera), so they take a scalar loop.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f,avx512vl,avx512dq"), always_inline)) inline void paint_disc_avx512(
    const DiscSpan& d, const CoverageView& cov, std::uint32_t key) {
    const DiscConsts512 disc = disc_consts_avx512(d.x, d.y, d.R2, d.eps, d.lo, d.hi);
    const __m512d eight = _mm512_set1_pd(8.0);
    const __m512i none_l = _mm512_set1_epi64(1 << 28), none_r = _mm512_set1_epi64(-(1 << 28));
    const __m512i ones = _mm512_set1_epi64(-1), zero_i = _mm512_setzero_si512();
    const __m512i c63 = _mm512_set1_epi64(63);
    __m512d row = _mm512_add_pd(_mm512_set1_pd(static_cast<double>(d.yl)), _mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0));
    const std::size_t j_first = static_cast<std::size_t>(d.yl - cov.y0);
    const int last = d.yh - d.yl;
    for (int k = 0; k <= last; k += 8) {
        const Chords512 c = chords_avx512(row, disc);
        const __mmask8 in_disc = static_cast<__mmask8>(c.in_disc & (last - k >= 7 ? 0xFF : (2u << (last - k)) - 1));
        const __mmask8 decided = c.decided;
        const __m512d lc = c.lc, rc = c.rc;
        const __mmask8 filled = static_cast<__mmask8>(in_disc & decided & _mm512_cmp_pd_mask(lc, rc, _CMP_LE_OQ));
        row = _mm512_add_pd(row, eight);
        const std::size_t j = j_first + static_cast<std::size_t>(k);
        if (filled != 0) {
            const __m512i l = _mm512_mask_mov_epi64(none_l, filled, _mm512_cvtpd_epi64(lc));
            const __m512i r = _mm512_mask_mov_epi64(none_r, filled, _mm512_cvtpd_epi64(rc));
            for (int w = d.wl; w <= d.wh; ++w) {
                const __m512i base = _mm512_set1_epi64(64 * w);
                // Shift counts past 63 give 0, so only negative counts need clamping.
                const __m512i lo = _mm512_max_epi64(_mm512_sub_epi64(l, base), zero_i);
                const __m512i hi = _mm512_max_epi64(_mm512_sub_epi64(_mm512_add_epi64(base, c63), r), zero_i);
                const __m512i m = _mm512_and_si512(_mm512_sllv_epi64(ones, lo), _mm512_srlv_epi64(ones, hi));
                std::uint64_t* at = cov.bits + static_cast<std::size_t>(w) * cov.col_stride + j;
                const __m512i have = _mm512_loadu_si512(at);
                const __m512i fresh = _mm512_andnot_si512(have, m);
                const __mmask8 any = _mm512_test_epi64_mask(fresh, fresh);
                if (any == 0) continue;
                _mm512_storeu_si512(at, _mm512_or_si512(have, m));
                alignas(64) std::uint64_t f[8];
                _mm512_store_si512(f, fresh);
                for (unsigned lanes = any; lanes != 0; lanes &= lanes - 1) {
                    const int t = __builtin_ctz(lanes);
                    give(cov.keys + (j + static_cast<std::size_t>(t)) * cov.key_stride + 64 * static_cast<std::size_t>(w), f[t], key);
                }
            }
        }
        for (unsigned back = static_cast<__mmask8>(in_disc & ~decided); back != 0; back &= back - 1) {
            const int t = __builtin_ctz(back);
            std::int32_t sl, sr;
            exact_row_span(d, d.yl + k + t, sl, sr);
            if (sl <= sr) paint_row(cov, j + static_cast<std::size_t>(t), sl, sr, key);
        }
    }
}

// [floor(c - R), ceil(c + R)] within [clip_lo, clip_hi]: every row (column) the disc covers,
// and at most one more on each side. A rounding error in c -/+ R can only move an end past
// a row at distance R + 1 - 1e-15 or more, which the disc does not cover, while c and R are
// below 2^50; from there (absurd coordinates) (py - c)^2 itself rounds by whole units, so the
// range is disc_range's, as the naive renderer takes it.
[[gnu::always_inline]] inline bool tight_range(double c, double R, int clip_lo, int clip_hi, int& lo, int& hi) {
    if (!(std::abs(c) < 0x1p50 && R < 0x1p50)) return disc_range(c, R, clip_lo, clip_hi, lo, hi);
    const double vl = clampd(std::floor(c - R), clip_lo - 1.0, clip_hi + 1.0);
    const double vh = clampd(std::ceil(c + R), clip_lo - 1.0, clip_hi + 1.0);
    lo = std::max(static_cast<int>(vl), clip_lo);
    hi = std::min(static_cast<int>(vh), clip_hi);
    return lo <= hi;
}

// The disc of sample s within the clip, as paint_disc takes it; false if it has no pixel there.
// A repeat of the previous sample adds nothing and is skipped.
[[gnu::always_inline]] inline bool next_disc(const SplinePoint& s, const SplinePoint*& prev, const PixelRect& clip,
                                             DiscSpan& d) {
    if (prev != nullptr && prev->x == s.x && prev->y == s.y && prev->r == s.r) return false;
    prev = &s;
    double R, R2;
    if (!disc_valid(s, R, R2)) return false;
    int xl, xh, yl, yh;
    if (!tight_range(s.x, R, clip.x0, clip.x1 - 1, xl, xh)) return false;
    if (!tight_range(s.y, R, clip.y0, clip.y1 - 1, yl, yh)) return false;
    d = {s.x, s.y, R2, 1e-10 * (R2 + std::abs(s.x) + 1.0), static_cast<double>(clip.x0), static_cast<double>(clip.x1 - 1),
         yl, yh, (xl - clip.x0) >> 6, (xh - clip.x0) >> 6};
    return true;
}

__attribute__((target("avx512f,avx512vl,avx512dq"))) void paint_samples_avx512(const SplinePoint* samples, std::size_t count,
                                                                               const PixelRect& clip, const CoverageView& cov,
                                                                               std::uint32_t key) {
    const SplinePoint* prev = nullptr;
    DiscSpan d;
    for (std::size_t i = 0; i < count; ++i)
        if (next_disc(samples[i], prev, clip, d)) paint_disc_avx512(d, cov, key);
}
#pragma GCC diagnostic pop

}  // namespace

int merge_disc_rows(const DiscRows& d, double* cur_l, double* cur_r, std::int32_t* special, AsideSpans& aside,
                    bool& any) {
    switch (row_kernel()) {
        case RowKernel::Avx512: return merge_rows_avx512(d, cur_l, cur_r, special, aside, any);
        case RowKernel::Avx2: return merge_rows_avx2(d, cur_l, cur_r, special, aside, any);
        case RowKernel::Scalar: break;
    }
    int ns = 0;
    for (int py = d.yl; py <= d.yh; ++py) special[ns++] = py;
    return ns;
}

}  // namespace spt::detail

namespace spt {

void detail::paint_samples(const SplinePoint* samples, std::size_t count, const PixelRect& clip,
                           const CoverageView& cov, std::uint32_t key) {
    const RowKernel kernel = row_kernel();
    if (kernel == RowKernel::Avx512) return paint_samples_avx512(samples, count, clip, cov, key);
    const SplinePoint* prev = nullptr;
    DiscSpan d;
    for (std::size_t i = 0; i < count; ++i) {
        if (!next_disc(samples[i], prev, clip, d)) continue;
        if (kernel == RowKernel::Avx2)
            paint_disc_by_rows(d, cov, key, disc_spans_avx2);
        else
            paint_disc_by_rows(d, cov, key, disc_spans_scalar);
    }
}

RowKernel best_row_kernel() { return detail::g_best_kernel; }
void set_row_kernel(RowKernel kernel) {
    detail::g_kernel.store(std::min(kernel, detail::g_best_kernel), std::memory_order_relaxed);
}
RowKernel row_kernel() { return detail::g_kernel.load(std::memory_order_relaxed); }

}  // namespace spt

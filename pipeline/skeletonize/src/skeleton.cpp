// CPU version of the collapsed-boundary saliency skeleton (see skeleton.hpp for the conventions).
// Everything runs on a padded copy of the crop (1 pixel of zeros on every side), so neighbour
// accesses never need bounds checks. All loops are iterative; scratch buffers are reused.
#include "spt/skeleton.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "spt/errors.hpp"

namespace spt {
namespace {

constexpr std::int32_t kNoSite = -(1 << 29);
constexpr std::int32_t kNoSiteBelow = (1 << 29);
constexpr float kHugeImportance = 1e30f;

// Simple-point table for 8-connected foreground / 4-connected background (Yokoi connectivity
// number == 1). Bit k of the index = neighbour k, counter-clockwise from East:
// 0 E, 1 NE, 2 N, 3 NW, 4 W, 5 SW, 6 S, 7 SE.
constexpr std::array<std::uint8_t, 256> make_simple_table() {
    std::array<std::uint8_t, 256> t{};
    for (int m = 0; m < 256; ++m) {
        int n8 = 0;
        for (int k = 0; k < 8; k += 2) {
            const int a = 1 - ((m >> k) & 1);
            const int b = 1 - ((m >> ((k + 1) & 7)) & 1);
            const int c = 1 - ((m >> ((k + 2) & 7)) & 1);
            n8 += a - a * b * c;
        }
        t[static_cast<std::size_t>(m)] = n8 == 1 ? 1 : 0;
    }
    return t;
}
constexpr std::array<std::uint8_t, 256> kSimple = make_simple_table();

// Thinning candidates: simple and not an end point (>= 2 neighbours), in one lookup (a popcount
// is a library call on the baseline x86-64 target).
constexpr std::array<std::uint8_t, 256> make_thinnable_table() {
    std::array<std::uint8_t, 256> t{};
    for (int m = 0; m < 256; ++m)
        t[static_cast<std::size_t>(m)] = kSimple[static_cast<std::size_t>(m)] && std::popcount(static_cast<unsigned>(m)) >= 2;
    return t;
}
constexpr std::array<std::uint8_t, 256> kThinnable = make_thinnable_table();

template <class T>
void ensure_size(std::vector<T>& v, std::size_t n) {
    if (v.size() < n) v.resize(n);
}

struct Grid {
    int pw, ph;
    // Neighbour offsets in tracing order NW, N, NE, W, E, SW, S, SE.
    std::array<std::int32_t, 8> nb;
    // Neighbour offsets in Yokoi order E, NE, N, NW, W, SW, S, SE.
    std::array<std::int32_t, 8> yk;
};

inline unsigned neighbour_mask_yokoi(const std::uint8_t* s, std::int32_t i, const Grid& g) {
    unsigned m = 0;
    for (int k = 0; k < 8; ++k) m |= (s[i + g.yk[static_cast<std::size_t>(k)]] != 0 ? 1u : 0u) << k;
    return m;
}

inline int neighbour_count(const std::uint8_t* s, std::int32_t i, const Grid& g) {
    int c = 0;
    for (int k = 0; k < 8; ++k) c += s[i + g.nb[static_cast<std::size_t>(k)]] != 0 ? 1 : 0;
    return c;
}

// Radius from the squared distance D to the nearest outside pixel: the disc
// (x - cx)^2 + (y - cy)^2 <= (r + 0.5)^2 = D - 0.5 holds exactly the lattice points strictly closer
// than that outside pixel (squared distances are integers), i.e. the maximal inscribed digital disc.
// Used for the saliency test. The EMITTED radius uses (r + 0.5)^2 = D - 0.75 instead (same lattice
// disc, see skeleton.hpp), which keeps the discs interpolated between points inside the shape.
inline double radius_of(std::int32_t d2) { return std::sqrt(static_cast<double>(d2) - 0.5) - 0.5; }

// Step 1 + EDT phase 1 (down pass). The padded grid has a margin of kMargin zero pixels, so every
// site (an outside pixel 4-adjacent to the shape) has all its neighbours inside the array.
// cracks[i] for a shape pixel: bit s = side s (top, right, bottom, left) faces an outside pixel;
// for an outside pixel: kSiteBit if it is a site.
constexpr int kMargin = 2;
constexpr std::uint8_t kSiteBit = 0x10;

void build_mask_and_boundary(const ShapeView& shape, SkeletonScratch& s, const Grid& g, std::size_t& area) {
    const int pw = g.pw, ph = g.ph;
    std::uint8_t* m = s.mask.data();
    std::memset(m, 0, static_cast<std::size_t>(pw) * kMargin);
    std::memset(m + static_cast<std::size_t>(ph - kMargin) * static_cast<std::size_t>(pw), 0,
                static_cast<std::size_t>(pw) * kMargin);
    std::size_t any = 0;
    for (int y = 0; y < shape.height; ++y) {
        std::uint8_t* row = m + static_cast<std::size_t>(y + kMargin) * static_cast<std::size_t>(pw);
        const std::uint8_t* src = shape.inside + static_cast<std::size_t>(y) * static_cast<std::size_t>(shape.width);
        row[0] = row[1] = 0;
        row[pw - 1] = row[pw - 2] = 0;
        for (int x = 0; x < shape.width; ++x) {
            const std::uint8_t v = src[x] != 0 ? 1 : 0;
            row[x + kMargin] = v;
            any += v;
        }
    }
    area = any;
    if (area == 0) return;

    std::uint8_t* cr = s.cracks.data();
    std::int32_t* cs = s.col_site.data();
    std::int32_t* contour = s.contour.data();
    s.boundary.clear();
    for (int x = 0; x < pw; ++x) cs[x] = kNoSite;
    for (int y = 1; y < ph - 1; ++y) {
        const std::int32_t base = y * pw;
        cs[base] = cs[base - pw];
        cs[base + pw - 1] = cs[base - 1];
        cr[base] = 0;
        cr[base + pw - 1] = 0;
        for (int x = 1; x < pw - 1; ++x) {
            const std::int32_t i = base + x;
            const unsigned t = m[i - pw], r = m[i + 1], b = m[i + pw], l = m[i - 1];
            unsigned bits;
            if (m[i]) {
                bits = (t ^ 1u) | ((r ^ 1u) << 1) | ((b ^ 1u) << 2) | ((l ^ 1u) << 3);
                if (bits) s.boundary.push_back(i);
                cs[i] = cs[i - pw];
            } else {
                bits = (t | r | b | l) ? kSiteBit : 0u;
                if (bits) {
                    contour[i] = -1;
                    cs[i] = y;
                } else {
                    cs[i] = cs[i - pw];
                }
            }
            cr[i] = static_cast<std::uint8_t>(bits);
        }
    }
    const std::int32_t last = (ph - 1) * pw;
    for (int x = 0; x < pw; ++x) cs[last + x] = cs[last - pw + x];
}

// EDT phase 1 (up pass): nearest site row in the column, above or below.
void column_pass_up(SkeletonScratch& s, const Grid& g) {
    const int pw = g.pw, ph = g.ph;
    std::int32_t* below = s.env_col.data();  // borrowed: pw entries
    for (int x = 0; x < pw; ++x) below[x] = kNoSiteBelow;
    const std::uint8_t* cr = s.cracks.data();
    std::int32_t* cs = s.col_site.data();
    for (int y = ph - 2; y >= 1; --y) {
        const std::int32_t base = y * pw;
        for (int x = 1; x < pw - 1; ++x) {
            const std::int32_t i = base + x;
            if (cr[i] & kSiteBit) below[x] = y;
            const std::int32_t up = cs[i];
            const std::int32_t dn = below[x];
            cs[i] = (dn - y < y - up) ? dn : up;
        }
    }
}

// Step 2: arc-length parameterization by crack following. Every boundary crack (a side of a shape
// pixel facing an outside pixel) belongs to exactly one closed crack loop. Walking a loop visits, in
// order, the outside pixels across its cracks (the sites of one contour: the outer boundary, or the
// pixels lining a hole); the parameter is the length of that chain of sites (steps 1 or sqrt(2)).
void parameterize_contours(SkeletonScratch& s, const Grid& g, bool eight) {
    const int pw = g.pw;
    const std::array<std::int32_t, 4> fwd{1, pw, -1, -pw};   // top: +x, right: +y, bottom: -x, left: -y
    const std::array<std::int32_t, 4> out{-pw, 1, pw, -1};   // outward normal of each side
    const std::uint8_t* m = s.mask.data();
    std::uint8_t* cr = s.cracks.data();
    float* param = s.param.data();
    std::int32_t* contour = s.contour.data();
    s.contour_length.clear();
    constexpr double kDiag = 1.4142135623730951;
    for (const std::int32_t b : s.boundary) {
        while ((cr[b] & 0xF) != 0) {
            const int s0 = std::countr_zero(static_cast<unsigned>(cr[b]));
            const std::int32_t cid = static_cast<std::int32_t>(s.contour_length.size());
            const std::int32_t o0 = b + out[static_cast<std::size_t>(s0)];
            if (contour[o0] < 0) {
                contour[o0] = cid;
                param[o0] = 0.f;
            }
            double len = 0.0;
            std::int32_t p = b;
            int side = s0;
            for (;;) {
                cr[p] = static_cast<std::uint8_t>(cr[p] & ~(1u << side));
                const std::int32_t r = p + fwd[static_cast<std::size_t>(side)];
                const std::int32_t q = r + out[static_cast<std::size_t>(side)];
                std::int32_t np;
                int ns;
                double step;
                if (m[q] && (m[r] || eight)) {  // concave turn: same outside pixel
                    np = q;
                    ns = (side + 3) & 3;
                    step = 0.0;
                } else if (m[r]) {  // straight on
                    np = r;
                    ns = side;
                    step = 1.0;
                } else {  // convex turn around p: the outside pixel moves diagonally
                    np = p;
                    ns = (side + 1) & 3;
                    step = kDiag;
                }
                if (np == b && ns == s0) {
                    len += step;
                    break;
                }
                if (step != 0.0) {
                    len += step;
                    const std::int32_t o = np + out[static_cast<std::size_t>(ns)];
                    if (contour[o] < 0) {
                        contour[o] = cid;
                        param[o] = static_cast<float>(len);
                    }
                }
                p = np;
                side = ns;
            }
            s.contour_length.push_back(static_cast<float>(len));
        }
    }
}

// EDT phase 2 (Felzenszwalb-Huttenlocher lower envelope per row), carrying the site. The
// parabola of column q is (u - q)^2 + g_q^2 = u^2 - 2 u q + h_q with h_q = g_q^2 + q^2, and every
// comparison of intersection points is done exactly in integers (cross-multiplied, denominators
// positive): no division, and the same decisions as exact arithmetic.
void row_pass(SkeletonScratch& s, const Grid& g) {
    const int pw = g.pw, ph = g.ph;
    const std::int32_t* cs = s.col_site.data();
    std::int32_t* site = s.site.data();
    std::int32_t* d2 = s.dist2.data();
    std::int32_t* v = s.env_col.data();
    std::int64_t* hv = s.env_f.data();
    const std::uint8_t* m = s.mask.data();
    for (int y = 1; y < ph - 1; ++y) {
        const std::int32_t base = y * pw;
        int k = -1;
        for (int x = 1; x < pw - 1; ++x) {
            const std::int32_t c = cs[base + x];
            // A column without any site holds a sentinel: its parabola is never the lowest at a
            // shape pixel (whose own column has sites), and its height would overflow the products.
            if (c == kNoSite || c == kNoSiteBelow) continue;
            const std::int64_t gy = y - c;
            const std::int64_t hx = gy * gy + static_cast<std::int64_t>(x) * x;
            // Drop parabolas hidden by x's: its intersection with the top one lies at or left of
            // the top one's own left boundary (the bottom parabola has none).
            while (k >= 1 && (hx - hv[k]) * (v[k] - v[k - 1]) <= (hv[k] - hv[k - 1]) * (x - v[k])) --k;
            ++k;
            v[k] = x;
            hv[k] = hx;
        }
        if (k < 0) continue;
        int j = 0;
        for (int u = 1; u < pw - 1; ++u) {
            // Move on while the next parabola's left boundary lies strictly left of u.
            while (j < k && hv[j + 1] - hv[j] < 2 * static_cast<std::int64_t>(u) * (v[j + 1] - v[j])) ++j;
            const std::int32_t i = base + u;
            if (!m[i]) continue;
            const std::int32_t vx = v[j];
            const std::int64_t du = u - vx;
            site[i] = cs[base + vx] * pw + vx;
            d2[i] = static_cast<std::int32_t>(du * du + hv[j] - static_cast<std::int64_t>(vx) * vx);
        }
    }
}

// Step 4: importance + saliency selection; fills skel (0/1) and skel_list.
void select_skeleton(SkeletonScratch& s, const Grid& g, const SkeletonParams& p) {
    const int pw = g.pw, ph = g.ph;
    const std::uint8_t* m = s.mask.data();
    const std::int32_t* site = s.site.data();
    const std::int32_t* d2 = s.dist2.data();
    const float* param = s.param.data();
    const std::int32_t* contour = s.contour.data();
    const float* clen = s.contour_length.data();
    std::uint8_t* sk = s.skel.data();
    std::memset(sk, 0, static_cast<std::size_t>(pw) * static_cast<std::size_t>(ph));
    s.skel_list.clear();
    const float floor_imp = static_cast<float>(p.importance_floor);
    const double sig = std::max(0.0, p.saliency);
    const bool keep0 = p.keep_zero_radius;
    for (int y = 1; y < ph - 1; ++y) {
        const std::int32_t base = y * pw;
        for (int x = 1; x < pw - 1; ++x) {
            const std::int32_t i = base + x;
            if (!m[i]) continue;
            const std::int32_t r2 = d2[i];
            if (r2 <= 1 && !keep0) continue;  // a boundary pixel: the reference's "radius 0"
            const std::int32_t a = site[i];
            const std::int32_t ca = contour[a];
            const float pa = param[a];
            float imp = 0.f;
            for (const std::int32_t n : {i + 1, i + pw}) {
                if (!m[n]) continue;
                const std::int32_t b = site[n];
                if (b == a) continue;
                if (contour[b] != ca) {
                    imp = kHugeImportance;
                    break;
                }
                float d = std::fabs(pa - param[b]);
                d = std::min(d, clen[ca] - d);
                imp = std::max(imp, d);
            }
            // Thin parts: a pixel with both opposite 4-neighbours outside (a 1-px-wide line or a
            // 1-px bump) has its two sides collapsed onto it; their boundary distance is its importance.
            if (imp < kHugeImportance && r2 <= 1) {
                for (const std::int32_t o : {pw, 1}) {
                    if (m[i - o] || m[i + o]) continue;
                    const std::int32_t a0 = i - o, b0 = i + o;
                    if (contour[a0] != contour[b0]) {
                        imp = kHugeImportance;
                        break;
                    }
                    float d = std::fabs(param[a0] - param[b0]);
                    d = std::min(d, clen[contour[a0]] - d);
                    imp = std::max(imp, d);
                }
            }
            if (!(imp > floor_imp)) continue;
            if (static_cast<double>(imp) < sig * radius_of(r2)) continue;
            sk[i] = 1;
            s.skel_list.push_back(i);
        }
    }
}

// Step 5a: thin to one pixel. Directional parallel thinning (Rosenfeld): in each sub-iteration,
// all pixels that are border pixels in one direction (N, S, E, W neighbour unset), 8-simple and not
// end points (>= 2 neighbours) are found on the current state and then removed together. This
// preserves 8-connectivity, holes and end points and, unlike sequential raster deletion, does not
// erode 2-pixel-thick lines from one end. Repeated until stable (usually 1-2 rounds).
void thin(SkeletonScratch& s, const Grid& g) {
    std::uint8_t* sk = s.skel.data();
    const std::array<std::int32_t, 4> dir{-g.pw, g.pw, 1, -1};
    std::vector<std::int32_t>& cand = s.fragment;
    bool changed = true;
    while (changed) {
        changed = false;
        for (const std::int32_t d : dir) {
            cand.clear();
            for (const std::int32_t i : s.skel_list) {
                if (!sk[i] || sk[i + d]) continue;
                const unsigned nm = neighbour_mask_yokoi(sk, i, g);
                if (kThinnable[nm]) cand.push_back(i);
            }
            for (const std::int32_t i : cand) sk[i] = 0;
            changed |= !cand.empty();
        }
        if (changed) std::erase_if(s.skel_list, [sk](std::int32_t i) { return sk[i] == 0; });
    }
}

// Step 5b: spur pruning. A terminal branch (end point ... pixel before a junction J) is removed
// when every disc along it lies inside J's disc (within `tol` pixels): the rebuilt shape keeps the
// pixels, the branch count drops. Lattice points of the disc at p satisfy |q - p|^2 <= D_p - 1, those
// of J's disc |q - J|^2 <= D_J - 1, so sqrt(D_p - 1) + |p - J| <= sqrt(D_J - 1) + tol is enough.
// Repeated (a junction that loses its spurs may leave a new spur) at most a few rounds.
void prune_spurs(SkeletonScratch& s, const Grid& g, int max_loss) {
    std::vector<std::array<int, 3>>& support = s.support;
    std::uint8_t* sk = s.skel.data();
    std::uint8_t* deg = s.visited.data();
    const std::int32_t* d2 = s.dist2.data();
    const int pw = g.pw;
    std::vector<std::int32_t>& path = s.fragment;
    for (int round = 0; round < 4; ++round) {
        for (const std::int32_t i : s.skel_list) deg[i] = static_cast<std::uint8_t>(neighbour_count(sk, i, g));
        bool removed = false;
        for (const std::int32_t e : s.skel_list) {
            if (!sk[e] || deg[e] != 1) continue;
            path.clear();
            std::int32_t prev = -1, cur = e, junction = -1;
            for (;;) {
                path.push_back(cur);
                std::int32_t next = -1;
                for (const std::int32_t o : g.nb) {
                    const std::int32_t n = cur + o;
                    if (sk[n] && n != prev) {
                        next = n;
                        break;
                    }
                }
                if (next < 0 || deg[next] == 1) break;  // a plain line: not a spur
                if (deg[next] >= 3) {
                    junction = next;
                    break;
                }
                if (path.size() > 64) break;
                prev = cur;
                cur = next;
            }
            if (junction < 0) continue;
            // Support discs: the junction and the other skeleton pixels within 2 px of it.
            support.clear();
            const int jx = junction % pw, jy = junction / pw;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) {
                    const std::int32_t q = junction + dy * pw + dx;
                    if (q >= 0 && q < g.pw * g.ph && sk[q] && std::find(path.begin(), path.end(), q) == path.end())
                        support.push_back({jx + dx, jy + dy, d2[q] - 1});
                }
            const double rj = std::sqrt(static_cast<double>(d2[junction] - 1)) + 1e-9;
            int lost = 0;
            bool contained = true;
            for (const std::int32_t p : path) {
                const int px = p % pw, py = p / pw;
                const double dx = px - jx, dy = py - jy;
                const std::int32_t lim = d2[p] - 1;
                if (std::sqrt(static_cast<double>(lim)) + std::sqrt(dx * dx + dy * dy) <= rj) continue;
                // Exact: the lattice points of p's disc that no support disc holds.
                const int rad = static_cast<int>(std::sqrt(static_cast<double>(lim)));
                for (int qy = -rad; qy <= rad && contained; ++qy)
                    for (int qx = -rad; qx <= rad; ++qx) {
                        if (qx * qx + qy * qy > lim) continue;
                        const int ax = px + qx, ay = py + qy;
                        bool in = false;
                        for (const auto& sp : support) {
                            const int ex = ax - sp[0], ey = ay - sp[1];
                            if (ex * ex + ey * ey <= sp[2]) {
                                in = true;
                                break;
                            }
                        }
                        if (!in && ++lost > max_loss) {
                            contained = false;
                            break;
                        }
                    }
                if (!contained) break;
            }
            if (!contained) continue;
            for (const std::int32_t p : path) sk[p] = 0;
            // The junction keeps the other branches; its degree drops (it may become a chain pixel).
            deg[junction] = static_cast<std::uint8_t>(neighbour_count(sk, junction, g));
            removed = true;
        }
        if (!removed) break;
        std::erase_if(s.skel_list, [sk](std::int32_t i) { return sk[i] == 0; });
    }
}

// Step 5c: remove 8-connected fragments with fewer than min_px pixels. The fragment holding the
// deepest skeleton pixel (largest radius, first in raster order) is always kept, so a small shape
// whose whole skeleton is short (a disc: one pixel) is not erased.
void drop_small_fragments(SkeletonScratch& s, const Grid& g, double min_px) {
    std::uint8_t* sk = s.skel.data();
    std::uint8_t* vis = s.visited.data();
    const std::int32_t* d2 = s.dist2.data();
    std::int32_t deepest = -1;
    for (const std::int32_t i : s.skel_list) {
        vis[i] = 0;
        if (deepest < 0 || d2[i] > d2[deepest]) deepest = i;
    }
    bool removed = false;
    for (const std::int32_t i : s.skel_list) {
        if (vis[i]) continue;
        s.fragment.clear();
        s.stack.clear();
        s.stack.push_back(i);
        vis[i] = 1;
        bool keep = false;
        while (!s.stack.empty()) {
            const std::int32_t c = s.stack.back();
            s.stack.pop_back();
            s.fragment.push_back(c);
            keep |= c == deepest;
            for (const std::int32_t o : g.nb) {
                const std::int32_t n = c + o;
                if (sk[n] && !vis[n]) {
                    vis[n] = 1;
                    s.stack.push_back(n);
                }
            }
        }
        if (!keep && static_cast<double>(s.fragment.size()) < min_px) {
            for (const std::int32_t c : s.fragment) sk[c] = 0;
            removed = true;
        }
    }
    if (removed) std::erase_if(s.skel_list, [sk](std::int32_t i) { return sk[i] == 0; });
}

// Sub-pixel placement: a one-pixel skeleton on pixel centres cannot sit in the middle of an
// even-width part. If a skeleton pixel i has a non-skeleton shape neighbour j at the same distance
// (the mirror pixel across the true medial line), the point moves to the midpoint of i and j (or the
// centre of the 2x2 block for a diagonal j) when the nearest outside pixel from there is farther; the
// distance is taken over the sites of the pixels around the midpoint (the pixels themselves when
// outside). Works in doubled coordinates: D4 = 4 * squared distance.
struct PointGeom {
    int hx, hy;         // point in half pixels (padded grid)
    std::int64_t d4;    // 4 * squared distance to the nearest outside pixel
};

PointGeom point_geom(const SkeletonScratch& s, const Grid& g, std::int32_t i) {
    const int pw = g.pw;
    const int px = i % pw, py = i / pw;
    const std::uint8_t* m = s.mask.data();
    const std::uint8_t* sk = s.skel.data();
    const std::int32_t* d2 = s.dist2.data();
    const std::int32_t* site = s.site.data();
    PointGeom best{2 * px, 2 * py, 4 * static_cast<std::int64_t>(d2[i])};
    auto d4_from = [&](int mx, int my, std::int32_t q) {
        const std::int32_t t = m[q] ? site[q] : q;
        const std::int64_t dx = 2 * (t % pw) - mx, dy = 2 * (t / pw) - my;
        return dx * dx + dy * dy;
    };
    static constexpr std::array<int, 8> kdx{-1, 0, 1, -1, 1, -1, 0, 1}, kdy{-1, -1, -1, 0, 0, 1, 1, 1};
    for (std::size_t k = 0; k < 8; ++k) {
        const std::int32_t j = i + g.nb[k];
        if (!m[j] || sk[j] || d2[j] != d2[i]) continue;
        const int dx = kdx[k], dy = kdy[k];
        const int mx = 2 * px + dx, my = 2 * py + dy;
        std::int64_t d4 = std::numeric_limits<std::int64_t>::max();
        if (dx != 0 && dy != 0) {
            for (const std::int32_t q : {i, j, i + dx, i + dy * pw}) d4 = std::min(d4, d4_from(mx, my, q));
        } else {
            const std::int32_t perp = dx != 0 ? pw : 1;
            for (const std::int32_t q : {i, j, i + perp, i - perp, j + perp, j - perp}) d4 = std::min(d4, d4_from(mx, my, q));
        }
        if (d4 > best.d4) best = PointGeom{mx, my, d4};
    }
    return best;
}

void emit_point(BranchList& out, const SkeletonScratch& s, const Grid& g, const ShapeView& shape, std::int32_t i) {
    const PointGeom p = point_geom(s, g, i);
    const float fx = static_cast<float>(shape.origin_x - kMargin) + 0.5f * static_cast<float>(p.hx);
    const float fy = static_cast<float>(shape.origin_y - kMargin) + 0.5f * static_cast<float>(p.hy);
    // Two neighbouring pixels moved onto the same midpoint: keep one point.
    if (out.x.size() > out.branch_point_offset.back() && out.x.back() == fx && out.y.back() == fy) return;
    out.x.push_back(fx);
    out.y.push_back(fy);
    out.r.push_back(static_cast<float>(std::sqrt(0.25 * static_cast<double>(p.d4) - 0.75) - 0.5));
}

void close_branch(BranchList& out) { out.branch_point_offset.push_back(static_cast<std::uint32_t>(out.x.size())); }

// Step 6: branch tracing. skel[i] holds 1 + (number of skeleton 8-neighbours) for skeleton pixels.
void trace_branches(SkeletonScratch& s, const Grid& g, const ShapeView& shape, BranchList& out) {
    std::uint8_t* sk = s.skel.data();
    std::uint8_t* vis = s.visited.data();
    for (const std::int32_t i : s.skel_list) {
        sk[i] = static_cast<std::uint8_t>(1 + neighbour_count(sk, i, g));
        vis[i] = 0;
    }
    auto is_chain = [sk](std::int32_t i) { return sk[i] == 3; };  // exactly two neighbours
    auto other_neighbour = [&](std::int32_t cur, std::int32_t prev) {
        for (const std::int32_t o : g.nb) {
            const std::int32_t n = cur + o;
            if (sk[n] && n != prev) return n;
        }
        return prev;  // unreachable for a chain pixel
    };
    // Branches from graph nodes (degree != 2).
    for (const std::int32_t i : s.skel_list) {
        if (is_chain(i)) continue;
        if (sk[i] == 1) {  // isolated pixel: a disc
            emit_point(out, s, g, shape, i);
            close_branch(out);
            continue;
        }
        for (const std::int32_t o : g.nb) {
            const std::int32_t n = i + o;
            if (!sk[n]) continue;
            if (!is_chain(n)) {
                if (n > i) {  // two adjacent nodes: one 2-point branch, emitted once
                    emit_point(out, s, g, shape, i);
                    emit_point(out, s, g, shape, n);
                    close_branch(out);
                }
                continue;
            }
            if (vis[n]) continue;
            emit_point(out, s, g, shape, i);
            std::int32_t prev = i;
            std::int32_t cur = n;
            for (;;) {
                emit_point(out, s, g, shape, cur);
                if (!is_chain(cur)) break;
                vis[cur] = 1;
                const std::int32_t next = other_neighbour(cur, prev);
                prev = cur;
                cur = next;
            }
            close_branch(out);
        }
    }
    // Closed loops without any node.
    for (const std::int32_t i : s.skel_list) {
        if (!is_chain(i) || vis[i]) continue;
        vis[i] = 1;
        emit_point(out, s, g, shape, i);
        std::int32_t prev = i;
        std::int32_t cur = other_neighbour(i, -1);
        for (;;) {
            emit_point(out, s, g, shape, cur);
            if (cur == i) break;
            vis[cur] = 1;
            const std::int32_t next = other_neighbour(cur, prev);
            prev = cur;
            cur = next;
        }
        close_branch(out);
    }
}

void emit_fallback(SkeletonScratch& s, const Grid& g, const ShapeView& shape, BranchList& out) {
    const std::uint8_t* m = s.mask.data();
    std::int32_t best = -1;
    std::int32_t best_d2 = -1;
    for (int y = 1; y < g.ph - 1; ++y) {
        for (int x = 1; x < g.pw - 1; ++x) {
            const std::int32_t i = y * g.pw + x;
            if (m[i] && s.dist2[static_cast<std::size_t>(i)] > best_d2) {
                best_d2 = s.dist2[static_cast<std::size_t>(i)];
                best = i;
            }
        }
    }
    if (best < 0) return;
    emit_point(out, s, g, shape, best);
    close_branch(out);
}

}  // namespace

void skeletonize_shape(const ShapeView& shape, const SkeletonParams& params, SkeletonScratch& s, BranchList& out) {
    if (shape.width < 0 || shape.height < 0) fail(kExitData, "skeletonize_shape: negative shape size");
    if (shape.width == 0 || shape.height == 0) return;
    if (shape.inside == nullptr) fail(kExitData, "skeletonize_shape: null shape pixels");
    if (static_cast<std::int64_t>(shape.width + 2 * kMargin) * (shape.height + 2 * kMargin) > (std::int64_t{1} << 30) ||
        shape.width > (1 << 15) || shape.height > (1 << 15))
        fail(kExitData, "skeletonize_shape: shape too large (" + std::to_string(shape.width) + "x" +
                            std::to_string(shape.height) + ")");
    if (out.branch_point_offset.empty()) out.branch_point_offset.push_back(0);

    Grid g{};
    g.pw = shape.width + 2 * kMargin;
    g.ph = shape.height + 2 * kMargin;
    const std::int32_t pw = g.pw;
    g.nb = {-pw - 1, -pw, -pw + 1, -1, 1, pw - 1, pw, pw + 1};
    g.yk = {1, -pw + 1, -pw, -pw - 1, -1, pw - 1, pw, pw + 1};
    s.pw = g.pw;
    s.ph = g.ph;

    const std::size_t n = static_cast<std::size_t>(g.pw) * static_cast<std::size_t>(g.ph);
    ensure_size(s.mask, n);
    ensure_size(s.cracks, n);
    ensure_size(s.param, n);
    ensure_size(s.contour, n);
    ensure_size(s.col_site, n);
    ensure_size(s.site, n);
    ensure_size(s.dist2, n);
    ensure_size(s.skel, n);
    ensure_size(s.visited, n);
    ensure_size(s.env_col, static_cast<std::size_t>(g.pw) + 1);
    ensure_size(s.env_f, static_cast<std::size_t>(g.pw) + 1);

    std::size_t area = 0;
    build_mask_and_boundary(shape, s, g, area);
    if (area == 0) return;
    column_pass_up(s, g);
    parameterize_contours(s, g, params.eight_connected);
    row_pass(s, g);
    select_skeleton(s, g, params);
    thin(s, g);
    if (params.spur_max_loss >= 0) prune_spurs(s, g, params.spur_max_loss);
    if (params.min_fragment_px > 0)
        drop_small_fragments(s, g,
                             std::min(params.min_fragment_px,
                                      params.min_fragment_rel * std::sqrt(static_cast<double>(area))));

    const std::size_t before = out.branch_count();
    trace_branches(s, g, shape, out);
    if (out.branch_count() == before && params.fallback_point) emit_fallback(s, g, shape, out);
}

}  // namespace spt

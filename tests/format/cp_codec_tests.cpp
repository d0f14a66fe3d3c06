#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "spt/cp_codec.hpp"
#include "spt/errors.hpp"

namespace spt {
namespace {

std::vector<std::int32_t> random_points(std::size_t n, std::int32_t lo, std::int32_t hi, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::int32_t> dist(lo, hi);
    std::vector<std::int32_t> v(3 * n);
    for (auto& x : v) x = dist(rng);
    return v;
}

// Control points as a fitter produces them on a 512x512 image with a 1/8 px grid: short smooth
// splines (4-12 points) along random curves, radii 1-30 px.
std::vector<std::int32_t> spline_like_points(std::size_t splines, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<std::int32_t> v;
    for (std::size_t s = 0; s < splines; ++s) {
        double x = u(rng) * 512, y = u(rng) * 512, r = 1 + u(rng) * 29, a = u(rng) * 6.283;
        const int n = 4 + static_cast<int>(u(rng) * 9);
        for (int k = 0; k < n; ++k) {
            v.push_back(static_cast<std::int32_t>(std::lround(x * 8)));
            v.push_back(static_cast<std::int32_t>(std::lround(y * 8)));
            v.push_back(static_cast<std::int32_t>(std::lround(r * 8)));
            a += (u(rng) - 0.5) * 0.6;
            x = std::clamp(x + 6 * std::cos(a), 0.0, 511.0);
            y = std::clamp(y + 6 * std::sin(a), 0.0, 511.0);
            r = std::clamp(r + (u(rng) - 0.5) * 2, 0.5, 40.0);
        }
    }
    return v;
}

void check_all_coders(const std::vector<std::int32_t>& v, const char* label) {
    const std::size_t n = v.size() / 3;
    const auto dz = encode_cp_delta_zstd(v);
    EXPECT_EQ(decode_cp_delta_zstd(dz, n), v);
    EXPECT_EQ(encode_cp_delta_zstd(v), dz) << "not deterministic";
    const auto di = encode_cp_draco_int(v);
    if (n > 0) {
        ASSERT_FALSE(di.empty());
        EXPECT_EQ(decode_cp_draco(di, n), v);
        EXPECT_EQ(encode_cp_draco_int(v), di) << "not deterministic";
    }
    const auto dq = encode_cp_draco_quantized(v);
    if (!dq.empty()) {
        EXPECT_EQ(decode_cp_draco(dq, n), v);
    }
    const CpEncoded best = encode_cp_best(v);
    EXPECT_EQ(decode_cp(best.coder, best.bytes, n), v);
    const CpEncoded serial = encode_cp_best(v, 1);  // candidates on one thread: the same choice and bytes
    EXPECT_EQ(serial.coder, best.coder);
    EXPECT_EQ(serial.bytes, best.bytes);
    EXPECT_LE(best.bytes.size(), dz.size());
    if (!di.empty()) {
        EXPECT_LE(best.bytes.size(), di.size());
    }
    if (!dq.empty()) {
        EXPECT_LE(best.bytes.size(), dq.size());
    }
    std::printf("[sizes] %-28s %7zu points (%8zu raw int32 bytes): delta+zstd %7zu  draco-int32 %7zu  draco-quantized %7zu  -> %s\n",
                label, n, v.size() * 4, dz.size(), di.size(), dq.size(), cp_coder_name(best.coder));
}

TEST(CpCodec, RandomData) {
    check_all_coders({}, "empty");
    check_all_coders(random_points(1, -5, 5, 1), "one point");
    check_all_coders(random_points(2, 0, 4095, 2), "two points");
    check_all_coders(random_points(1000, 0, 4095, 3), "random 1000 in 0..4095");
    check_all_coders(random_points(20000, -kCpMaxAbs, kCpMaxAbs, 4), "random 20000 full range");
}

TEST(CpCodec, SplineLikeData) {
    check_all_coders(spline_like_points(50, 5), "spline-like 50 splines");
    check_all_coders(spline_like_points(2000, 6), "spline-like 2000 splines");
    check_all_coders(spline_like_points(20000, 7), "spline-like 20000 splines");
}

TEST(CpCodec, ExtremeValues) {
    // Delta+zstd takes the full int32 range; Draco coders decline what they cannot code exactly.
    const std::vector<std::int32_t> v = {INT32_MIN, INT32_MAX, 0, INT32_MAX, INT32_MIN, -1};
    EXPECT_EQ(decode_cp_delta_zstd(encode_cp_delta_zstd(v), 2), v);
    EXPECT_TRUE(encode_cp_draco_int(v).empty());
    EXPECT_TRUE(encode_cp_draco_quantized(v).empty());
    const CpEncoded best = encode_cp_best(v);
    EXPECT_EQ(best.coder, CpCoder::DeltaZstd);
    const std::vector<std::int32_t> edge = {kCpMaxAbs, -kCpMaxAbs, 0, -kCpMaxAbs, kCpMaxAbs, 7};
    check_all_coders(edge, "grid-range edges");
}

TEST(CpCodec, DecodersRejectGarbageAndWrongCounts) {
    const auto v = spline_like_points(100, 8);
    const std::size_t n = v.size() / 3;
    const auto dz = encode_cp_delta_zstd(v);
    EXPECT_THROW((void)decode_cp_delta_zstd(dz, n + 1), Error);
    EXPECT_THROW((void)decode_cp_delta_zstd(dz, n - 1), Error);
    const auto di = encode_cp_draco_int(v);
    EXPECT_THROW((void)decode_cp_draco(di, n + 1), Error);
    EXPECT_THROW((void)decode_cp_draco({}, 0), Error);
    std::mt19937 rng(9);
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<std::uint8_t> junk(1 + rng() % 64);
        for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
        EXPECT_THROW((void)decode_cp_delta_zstd(junk, 10), Error);
        try {
            const auto got = decode_cp_draco(junk, 10);
            EXPECT_EQ(got.size(), 30u);
        } catch (const Error&) {
        }
    }
    // Truncated Draco streams: an error or (if Draco accepts a prefix) the right count.
    for (std::size_t len = 0; len < di.size(); len += 7) {
        try {
            const auto got = decode_cp_draco(std::span(di.data(), len), n);
            EXPECT_EQ(got.size(), v.size());
        } catch (const Error&) {
        }
    }
}

// Draco allocates for the point count its stream claims: a forged count (here 2^28 for a
// 100-point stream) is refused from the header, before Draco decodes anything.
TEST(CpCodec, ForgedDracoPointCountIsRefusedFromTheHeader) {
    const auto v = spline_like_points(100, 8);
    const std::size_t n = v.size() / 3;
    const auto di = encode_cp_draco_int(v);
    ASSERT_GE(di.size(), 15u);
    EXPECT_EQ(decode_cp_draco(di, n), v);
    auto forged = di;
    const std::uint32_t claim = 1u << 28;
    for (int i = 0; i < 4; ++i) forged[11 + i] = static_cast<std::uint8_t>(claim >> (8 * i));
    try {
        (void)decode_cp_draco(forged, n);
        ADD_FAILURE() << "forged count accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("point count does not match"), std::string::npos) << e.what();
    }
    // Even when the caller expects that count: a stream this short may not hold it.
    try {
        (void)decode_cp_draco(forged, claim);
        ADD_FAILURE() << "2^28 points in a short stream accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("more points than a stream of this size"), std::string::npos) << e.what();
    }
    // The writer never picks Draco for clouds denser than the reader accepts: 20000 equal points.
    const std::vector<std::int32_t> flat(3 * 20000, 5);
    const CpEncoded coded = encode_cp_best(flat, 1);
    EXPECT_TRUE(coded.coder == CpCoder::DeltaZstd || flat.size() / 3 <= kDracoMaxPointsPerByte * coded.bytes.size());
    EXPECT_EQ(decode_cp(coded.coder, coded.bytes, 20000), flat);
    auto with_metadata = di;
    with_metadata[9] = 0x80;  // the metadata flag
    EXPECT_THROW((void)decode_cp_draco(with_metadata, n), Error);
}

TEST(CpCodec, VersionsForProvenance) {
    const auto j = codec_versions();
    EXPECT_EQ(j.at("draco"), "1.5.5");
    EXPECT_FALSE(j.at("zstd").get<std::string>().empty());
    EXPECT_EQ(j.at("format"), "1.1");
    std::printf("[versions] %s\n", j.dump().c_str());
}

}  // namespace
}  // namespace spt

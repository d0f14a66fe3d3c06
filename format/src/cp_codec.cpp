// Control-point coders: delta + zstd and Draco point clouds (see cp_codec.hpp, SPEC.md §6).
#include "spt/cp_codec.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>
#include <memory>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/draco_version.h>
#include <draco/point_cloud/point_cloud_builder.h>
#include <xxhash.h>
#include <zstd.h>

#include "spt/container.hpp"
#include "zstd_frame.hpp"
#include "spt/errors.hpp"

namespace spt {
namespace {

constexpr int kCpZstdLevel = 9;
// Below this many values (x, y, r each count) a second thread costs more than it saves.
constexpr std::size_t kCpParallelMinValues = 3 * 4096;

[[noreturn]] void bad(const std::string& what) { fail(kExitData, what); }

std::uint64_t zigzag(std::int64_t v) {
    return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}
std::int64_t unzigzag(std::uint64_t u) {
    return static_cast<std::int64_t>(u >> 1) ^ -static_cast<std::int64_t>(u & 1);
}

bool in_exact_range(std::span<const std::int32_t> xyr) {
    return std::all_of(xyr.begin(), xyr.end(), [](std::int32_t v) { return v >= -kCpMaxAbs && v <= kCpMaxAbs; });
}

}  // namespace

const char* cp_coder_name(CpCoder coder) {
    switch (coder) {
        case CpCoder::DeltaZstd: return "delta+zstd";
        case CpCoder::DracoInt: return "draco-int32";
        case CpCoder::DracoQuantized: return "draco-quantized";
    }
    return "unknown";
}

std::vector<std::uint8_t> encode_cp_delta_zstd(std::span<const std::int32_t> xyr) {
    const std::size_t count = xyr.size() / 3;
    std::vector<std::uint8_t> varints;
    varints.reserve(xyr.size() * 2);
    for (std::size_t c = 0; c < 3; ++c) {
        std::int64_t prev = 0;
        for (std::size_t i = 0; i < count; ++i) {
            const std::int64_t v = xyr[3 * i + c];
            std::uint64_t u = zigzag(v - prev);
            prev = v;
            while (u >= 0x80) {
                varints.push_back(static_cast<std::uint8_t>(u | 0x80));
                u >>= 7;
            }
            varints.push_back(static_cast<std::uint8_t>(u));
        }
    }
    std::vector<std::uint8_t> out(ZSTD_compressBound(varints.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), varints.data(), varints.size(), kCpZstdLevel);
    if (ZSTD_isError(n)) fail(kExitIo, std::string("zstd: ") + ZSTD_getErrorName(n));
    out.resize(n);
    return out;
}

std::vector<std::int32_t> decode_cp_delta_zstd(std::span<const std::uint8_t> bytes, std::size_t count) {
    // Each delta of two values within int32 range fits in 5 varint bytes.
    const std::size_t max_raw = count * 3 * 5;
    const unsigned long long size = ZSTD_getFrameContentSize(bytes.data(), bytes.size());
    if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) bad("delta+zstd: not a zstd frame");
    if (size > max_raw || size < count * 3) bad("delta+zstd: decoded size does not fit the control-point count");
    std::vector<std::uint8_t> raw;
    if (!detail::zstd_decompress_exact(bytes, static_cast<std::size_t>(size), raw)) bad("delta+zstd: zstd stream is damaged");
    std::vector<std::int32_t> xyr(count * 3);
    std::size_t pos = 0;
    for (std::size_t c = 0; c < 3; ++c) {
        std::int64_t prev = 0;
        for (std::size_t i = 0; i < count; ++i) {
            std::uint64_t u = 0;
            int shift = 0;
            for (;;) {
                if (pos >= raw.size()) bad("delta+zstd: varint stream ends early");
                if (shift > 35) bad("delta+zstd: varint too long");
                const std::uint8_t b = raw[pos++];
                u |= static_cast<std::uint64_t>(b & 0x7f) << shift;
                shift += 7;
                if (!(b & 0x80)) break;
            }
            const std::int64_t v = prev + unzigzag(u);
            if (v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max())
                bad("delta+zstd: value out of range");
            xyr[3 * i + c] = static_cast<std::int32_t>(v);
            prev = v;
        }
    }
    if (pos != raw.size()) bad("delta+zstd: trailing bytes after the control points");
    return xyr;
}

static std::vector<std::uint8_t> encode_point_cloud(const draco::PointCloud& pc) {
    draco::Encoder encoder;
    encoder.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
    encoder.SetSpeedOptions(0, 0);
    draco::EncoderBuffer buffer;
    const draco::Status status = encoder.EncodePointCloudToBuffer(pc, &buffer);
    if (!status.ok()) return {};
    return {reinterpret_cast<const std::uint8_t*>(buffer.data()),
            reinterpret_cast<const std::uint8_t*>(buffer.data()) + buffer.size()};
}

std::vector<std::uint8_t> encode_cp_draco_int(std::span<const std::int32_t> xyr) {
    const std::size_t count = xyr.size() / 3;
    if (count == 0 || !in_exact_range(xyr)) return {};
    draco::PointCloudBuilder builder;
    builder.Start(static_cast<draco::PointIndex::ValueType>(count));
    const int att = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_INT32);
    builder.SetAttributeValuesForAllPoints(att, xyr.data(), 3 * sizeof(std::int32_t));
    std::unique_ptr<draco::PointCloud> pc = builder.Finalize(false);
    if (!pc) return {};
    return encode_point_cloud(*pc);
}

std::vector<std::uint8_t> encode_cp_draco_quantized(std::span<const std::int32_t> xyr) {
    const std::size_t count = xyr.size() / 3;
    if (count == 0 || !in_exact_range(xyr)) return {};
    std::int32_t lo[3], hi[3];
    for (int c = 0; c < 3; ++c) lo[c] = hi[c] = xyr[c];
    for (std::size_t i = 0; i < count; ++i)
        for (int c = 0; c < 3; ++c) {
            lo[c] = std::min(lo[c], xyr[3 * i + c]);
            hi[c] = std::max(hi[c], xyr[3 * i + c]);
        }
    std::int64_t span = 1;
    for (int c = 0; c < 3; ++c) span = std::max<std::int64_t>(span, std::int64_t{hi[c]} - lo[c]);
    int bits = 1;
    while (((std::int64_t{1} << bits) - 1) < span) ++bits;
    if (bits > 24) return {};
    // Values relative to the origin are integers below 2^24: exact in float32, and with
    // range = 2^bits - 1 the quantization step is exactly 1.
    std::vector<float> values(xyr.size());
    for (std::size_t i = 0; i < count; ++i)
        for (int c = 0; c < 3; ++c) values[3 * i + c] = static_cast<float>(xyr[3 * i + c]);
    draco::PointCloudBuilder builder;
    builder.Start(static_cast<draco::PointIndex::ValueType>(count));
    const int att = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    builder.SetAttributeValuesForAllPoints(att, values.data(), 3 * sizeof(float));
    std::unique_ptr<draco::PointCloud> pc = builder.Finalize(false);
    if (!pc) return {};
    draco::Encoder encoder;
    encoder.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
    encoder.SetSpeedOptions(0, 0);
    const float origin[3] = {static_cast<float>(lo[0]), static_cast<float>(lo[1]), static_cast<float>(lo[2])};
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, bits, 3, origin,
                                             static_cast<float>((std::int64_t{1} << bits) - 1));
    draco::EncoderBuffer buffer;
    if (!encoder.EncodePointCloudToBuffer(*pc, &buffer).ok()) return {};
    std::vector<std::uint8_t> out(reinterpret_cast<const std::uint8_t*>(buffer.data()),
                                  reinterpret_cast<const std::uint8_t*>(buffer.data()) + buffer.size());
    // Guard against any rounding surprise: the coder must be exact, or it is not used.
    try {
        if (decode_cp_draco(out, count) != std::vector<std::int32_t>(xyr.begin(), xyr.end())) return {};
    } catch (const Error&) {
        return {};
    }
    return out;
}

std::vector<std::int32_t> decode_cp_draco(std::span<const std::uint8_t> bytes, std::size_t count) {
    if (bytes.empty()) bad("draco: empty stream");
    // The header before Draco sees it: Draco allocates for the point count it reads, so a forged
    // count would cost gigabytes before the count check below. Ours are version-2 sequential
    // point clouds without metadata: "DRACO", major, minor, type 0, method 0, flags (u16) 0,
    // then the point count (i32).
    if (bytes.size() < 15 || std::memcmp(bytes.data(), "DRACO", 5) != 0) bad("draco: not a Draco stream");
    if (bytes[5] != 2 || bytes[7] != 0 || bytes[8] != 0 || bytes[9] != 0 || bytes[10] != 0)
        bad("draco: not a version-2 sequential point cloud without metadata");
    const std::uint32_t points = std::uint32_t(bytes[11]) | std::uint32_t(bytes[12]) << 8 |
                                 std::uint32_t(bytes[13]) << 16 | std::uint32_t(bytes[14]) << 24;
    if (points != count) bad("draco: point count does not match");
    if (count > kDracoMaxPointsPerByte * bytes.size()) bad("draco: more points than a stream of this size may hold");
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::Decoder decoder;
    auto result = decoder.DecodePointCloudFromBuffer(&buffer);
    if (!result.ok()) bad("draco: " + result.status().error_msg_string());
    const std::unique_ptr<draco::PointCloud> pc = std::move(result).value();
    if (!pc || pc->num_points() != count) bad("draco: point count does not match");
    const draco::PointAttribute* att = pc->GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (!att || att->num_components() != 3) bad("draco: no 3-component position attribute");
    const bool is_int = att->data_type() == draco::DT_INT32;
    if (!is_int && att->data_type() != draco::DT_FLOAT32) bad("draco: unexpected attribute type");
    std::vector<std::int32_t> xyr(count * 3);
    for (std::size_t i = 0; i < count; ++i) {
        const draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(static_cast<std::uint32_t>(i)));
        if (avi.value() >= att->size()) bad("draco: attribute index out of range");
        if (is_int) {
            std::int32_t v[3];
            att->GetValue(avi, v);
            for (int c = 0; c < 3; ++c) xyr[3 * i + c] = v[c];
        } else {
            float v[3];
            att->GetValue(avi, v);
            for (int c = 0; c < 3; ++c) {
                if (!std::isfinite(v[c]) || std::nearbyint(v[c]) != v[c] || std::fabs(v[c]) > kCpMaxAbs)
                    bad("draco: value is not on the integer grid");
                xyr[3 * i + c] = static_cast<std::int32_t>(v[c]);
            }
        }
    }
    return xyr;
}

CpEncoded encode_cp_best(std::span<const std::int32_t> xyr, int threads) {
    // The two candidates are independent: Draco codes on a second thread when there is enough
    // work to pay for one. The choice depends only on the sizes, never on the timing.
    const bool parallel = threads != 1 && xyr.size() >= kCpParallelMinValues;
    auto draco = std::async(parallel ? std::launch::async : std::launch::deferred,
                            [xyr] { return encode_cp_draco_int(xyr); });
    CpEncoded best{CpCoder::DeltaZstd, encode_cp_delta_zstd(xyr)};
    std::vector<std::uint8_t> d = draco.get();
    if (!d.empty() && d.size() < best.bytes.size() && xyr.size() / 3 <= kDracoMaxPointsPerByte * d.size())
        best = {CpCoder::DracoInt, std::move(d)};
    return best;
}

std::vector<std::int32_t> decode_cp(CpCoder coder, std::span<const std::uint8_t> bytes, std::size_t count) {
    std::vector<std::int32_t> xyr;
    switch (coder) {
        case CpCoder::DeltaZstd: xyr = decode_cp_delta_zstd(bytes, count); break;
        case CpCoder::DracoInt:
        case CpCoder::DracoQuantized: xyr = decode_cp_draco(bytes, count); break;
        default: bad("unknown control-point coder");
    }
    // Every coder's values must be what a writer may write (SPEC section 6).
    if (!in_exact_range(xyr)) bad("a packed control-point value is beyond +-(2^23 - 1)");
    return xyr;
}

nlohmann::json codec_versions() {
    const unsigned v = XXH_versionNumber();
    return {{"draco", draco::kDracoVersion},
            {"zstd", ZSTD_versionString()},
            {"xxhash", std::to_string(v / 10000) + "." + std::to_string(v / 100 % 100) + "." + std::to_string(v % 100)},
            {"format", std::to_string(kFormatMajor) + "." + std::to_string(kFormatMinor)}};
}

}  // namespace spt

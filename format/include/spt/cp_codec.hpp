// Coders for quantized spline control points: arrays of integer (x, y, r) triples, stored
// interleaved (x0, y0, r0, x1, y1, r1, ...), in grid units of Document::quant_step pixels.
// Both coders are exact and keep order and count. Byte layouts: format/SPEC.md section 6.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace spt {

// Identifiers stored in the packed SPLN form (one byte).
enum class CpCoder : std::uint8_t {
    DeltaZstd = 0,      // zigzag deltas per component, LEB128 varints, planar, zstd
    DracoInt = 1,       // Draco point cloud, INT32 POSITION attribute, sequential, no quantization
    DracoQuantized = 2, // Draco point cloud, FLOAT32 POSITION, explicit quantization on the integer grid
};

const char* cp_coder_name(CpCoder coder);

// Largest magnitude of a quantized coordinate that the coders accept (|v| <= kCpMaxAbs).
inline constexpr std::int32_t kCpMaxAbs = (1 << 23) - 1;
// Most points a Draco stream may hold per byte. Draco's decoder allocates for every point before
// it finds a stream short, so a stream may claim only this many (ours hold ~0.3 a byte);
// writers code denser clouds with delta+zstd, whose decoder grows only with its output.
inline constexpr std::size_t kDracoMaxPointsPerByte = 64;

// Delta + zstd. decode_* need the expected triple count and throw spt::Error(kExitData, what)
// (message without file/chunk prefix) on any malformed input.
std::vector<std::uint8_t> encode_cp_delta_zstd(std::span<const std::int32_t> xyr);
std::vector<std::int32_t> decode_cp_delta_zstd(std::span<const std::uint8_t> bytes, std::size_t count);

// Draco point cloud coders. Return an empty vector when Draco cannot code the input (e.g. zero
// points, or values outside the coder's exact range); the caller then uses another coder.
std::vector<std::uint8_t> encode_cp_draco_int(std::span<const std::int32_t> xyr);
std::vector<std::uint8_t> encode_cp_draco_quantized(std::span<const std::int32_t> xyr);
// Decodes either Draco form (the stream says which attribute type it holds).
std::vector<std::int32_t> decode_cp_draco(std::span<const std::uint8_t> bytes, std::size_t count);

// Encode with delta + zstd and with Draco (INT32 form) and keep the smaller (ties: delta + zstd).
// Deterministic. The quantized Draco form is never smaller than the INT32 one on our data (about
// 20 bytes larger per container) and takes twice as long, so only the decoder and the tests use
// it. threads == 1 codes the candidates one after the other, otherwise at once on two threads.
struct CpEncoded {
    CpCoder coder = CpCoder::DeltaZstd;
    std::vector<std::uint8_t> bytes;
};
CpEncoded encode_cp_best(std::span<const std::int32_t> xyr, int threads = 0);
// Throws spt::Error(kExitData) on a damaged stream or a value beyond +-kCpMaxAbs.
std::vector<std::int32_t> decode_cp(CpCoder coder, std::span<const std::uint8_t> bytes, std::size_t count);

// {"draco": "1.5.5", "zstd": "1.5.4", "xxhash": "0.8.1", "format": "1.0"} for META provenance.
nlohmann::json codec_versions();

}  // namespace spt

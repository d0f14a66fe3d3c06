// Reading and writing .spt containers (byte layout: format/SPEC.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "spt/document.hpp"
#include "spt/errors.hpp"
#include "spt/staged_file.hpp"

namespace spt {

inline constexpr std::uint16_t kFormatMajor = 1;
inline constexpr std::uint16_t kFormatMinor = 1;

// Serialize a document to canonical bytes (same document -> same bytes, for any thread count;
// threads == 1 keeps the control-point coding on the calling thread).
std::vector<std::uint8_t> serialize(const Document& doc, int threads = 0);
// Parse bytes; `name` (file name) appears in every error message. Throws spt::Error(kExitData).
Document deserialize(std::span<const std::uint8_t> bytes, const std::string& name);

// A packed document's control points as its serialization stores and reads them back (each
// coordinate to the nearest multiple of quant_step; values out of the coder's range are left for
// serialize to refuse). An edited document rendered after this is the image of the written file.
void snap_control_points(Document& doc);

// Files and pipes: path "-" is stdin/stdout. Writes go to a temporary file in the target
// folder, renamed into place only when complete; stdout is refused when it is a terminal.
Document read_container(const std::string& path);
void write_container(const Document& doc, const std::string& path, int threads = 0);

// Whole-file helpers shared by every tool (same "-" and atomic-rename rules).
std::vector<std::uint8_t> read_file_bytes(const std::string& path);
// read_file_bytes for a container: fails (exit 65) once the first 8 bytes are not its signature.
std::vector<std::uint8_t> read_container_bytes(const std::string& path);
void write_file_atomic(const std::string& path, std::span<const std::uint8_t> bytes);
// The first half of write_file_atomic (a file path, not "-"): the bytes complete and synced
// under a temporary name beside `path`; errors name `path`. commit_staged puts it in place.
StagedFile stage_file(const std::string& path, std::span<const std::uint8_t> bytes);

// A container-to-container stage: reads `input`, applies `step` to the document, writes
// `output`. Errors of the step and of serializing its result are about the data and name `input`.
template <class Step>
void transform_container(const std::string& input, const std::string& output, int threads, Step&& step) {
    Document doc = read_container(input);
    naming_file(input, [&] { step(doc); });
    write_file_atomic(output, naming_file(input, [&] { return serialize(doc, threads); }));
}

// The META chunk's JSON object (schemas/meta.schema.json): image header, per-channel name,
// kind and connectivity, packing parameters, and doc.meta under "meta". Dumped with
// nlohmann dump() (sorted keys, no spaces) it is the META payload.
nlohmann::json container_meta_json(const Document& doc);

// The chunk table of a container, without decoding payloads (header and every chunk's checksum
// are verified; the same errors as deserialize for a damaged layout). For `inspect`.
struct ChunkInfo {
    std::string type;              // 4 characters, e.g. "TREE", "END "
    std::uint64_t offset = 0;      // of the chunk header in the file
    std::uint32_t flags = 0;       // bit 0: payload is zstd-compressed
    std::uint64_t stored_length = 0;
    std::uint64_t raw_length = 0;
    bool critical = false;         // first letter uppercase
    bool known = false;            // a chunk type this reader understands
};
struct ContainerInfo {
    std::uint16_t major = 0, minor = 0;
    std::uint64_t required_features = 0;
    std::vector<ChunkInfo> chunks;
};
ContainerInfo list_chunks(std::span<const std::uint8_t> bytes, const std::string& name);

// Byte offsets of the fixed parts (SPEC.md): header size, chunk header and trailer sizes.
inline constexpr std::size_t kHeaderSize = 28;
inline constexpr std::size_t kChunkHeaderSize = 24;
inline constexpr std::size_t kChunkTrailerSize = 8;
// Low-level helper for tests and tools: append one chunk (type, flags, payload stored as is)
// with its checksum, exactly as the writer does.
void append_chunk(std::vector<std::uint8_t>& out, const char type[4], std::uint32_t flags,
                  std::span<const std::uint8_t> stored, std::uint64_t raw_length);
// A header with the given version and feature bits (checksum filled in).
std::vector<std::uint8_t> make_header(std::uint16_t major, std::uint16_t minor, std::uint64_t features);

}  // namespace spt

// Reading and writing .spt containers (byte layout: format/SPEC.md).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "spt/document.hpp"

namespace spt {

inline constexpr std::uint16_t kFormatMajor = 1;
inline constexpr std::uint16_t kFormatMinor = 0;

// Serialize a document to canonical bytes (same document -> same bytes).
std::vector<std::uint8_t> serialize(const Document& doc);
// Parse bytes; `name` (file name) appears in every error message. Throws spt::Error(kExitData).
Document deserialize(std::span<const std::uint8_t> bytes, const std::string& name);

// Files and pipes: path "-" is stdin/stdout. Writes go to a temporary file in the target
// folder, renamed into place only when complete; stdout is refused when it is a terminal.
Document read_container(const std::string& path);
void write_container(const Document& doc, const std::string& path);

// Whole-file helpers shared by every tool (same "-" and atomic-rename rules).
std::vector<std::uint8_t> read_file_bytes(const std::string& path);
void write_file_atomic(const std::string& path, std::span<const std::uint8_t> bytes);

}  // namespace spt

// `splinetree-inspect`: summaries of a container as JSON (schemas/inspect.schema.json) or text.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "spt/container.hpp"
#include "spt/document.hpp"

namespace spt {

// The --json summary: format_version, width, height, bit_depth, color_model, packed, lossless,
// quant_step, chunks, channels, meta, edits.
nlohmann::json inspect_summary(const Document& doc, const ContainerInfo& info);
std::string inspect_summary_text(const Document& doc, const ContainerInfo& info);

// Resolve --channel (a name such as "Y" or a decimal index); throws spt::Error(kExitUsage).
std::size_t resolve_channel(const Document& doc, const std::string& channel);

// One node: level, area, bbox, perimeter, circularity (4 pi A / P^2), complexity (P / A),
// depth, parent, children, removed, and its skeleton branches and splines.
// Throws spt::Error(kExitUsage) for a node id out of range.
nlohmann::json inspect_node(const Document& doc, std::size_t channel, std::uint64_t node);
std::string inspect_node_text(const Document& doc, std::size_t channel, std::uint64_t node);

}  // namespace spt

// Applying edit scripts to a document (DESIGN.md §4.5; docs/edit.md).
//
// Every operation acts on each channel it names (default: all), with the same geometry in
// every channel, so a colour edit moves luma and chroma together. Selectors are evaluated per
// channel, on that channel's tree and current shapes.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "spt/document.hpp"
#include "spt/edit_script.hpp"

namespace spt::edit {

// What one operation did, summed over channels (for -v output and tests).
struct OperationReport {
    std::string name;
    std::size_t nodes_selected = 0;
    std::size_t points_touched = 0;   // control points moved, deleted, inserted or copied
    std::size_t splines_touched = 0;  // splines changed, added or deleted
    std::size_t nodes_added = 0;      // paste: new nodes
};

// Containers loaded by "paste" operations, by path (loaded once per run).
struct SourceCache {
    std::map<std::string, Document> documents;
};

// Evaluates a selector on one channel: a 0/1 mask over its nodes. Errors name the script file
// and the selector's JSON path (unknown node id, pixel outside the image, ...).
std::vector<std::uint8_t> select_nodes(const Document& doc, const Channel& channel, const Selector& selector,
                                       const std::string& script_file);

// The smallest node whose shape holds pixel (x, y), or -1: from the pixel map when the channel
// has one, else from the splines (the deepest node whose union of discs covers the pixel).
long long smallest_node_at(const Document& doc, const Channel& channel, int x, int y);

// Applies every operation in order and records the script in doc.edits. A geometric edit
// (anything that moves, adds or deletes control points) drops that channel's pixel map, which
// no longer describes the shapes. Throws spt::Error(kExitData) with the operation's path.
std::vector<OperationReport> apply_script(Document& doc, const Script& script, SourceCache& sources);

}  // namespace spt::edit

// --channel NAME|INDEX on the command line (reconstruct, icicle, locate).
#pragma once

#include <algorithm>
#include <string>

#include "spt/document.hpp"
#include "spt/errors.hpp"

namespace spt {

// The channel called `name`, or with that index; empty = the first. Errors name `file`:
// 65 when the container has no channels, 64 for an unknown name (listing the channels).
inline const Channel& pick_channel(const Document& doc, const std::string& name, const std::string& file) {
    if (doc.channels.empty()) fail(kExitData, shown_path(file) + ": container has no channels");
    if (name.empty()) return doc.channels.front();
    for (const auto& c : doc.channels)
        if (c.name == name) return c;
    if (std::all_of(name.begin(), name.end(), [](char ch) { return ch >= '0' && ch <= '9'; }) && name.size() < 4) {
        const std::size_t k = std::stoul(name);
        if (k < doc.channels.size()) return doc.channels[k];
    }
    std::string names;
    for (const auto& c : doc.channels) names += (names.empty() ? "" : ", ") + c.name;
    fail(kExitUsage, shown_path(file) + ": no channel '" + name + "' (channels: " + names + ", or an index)");
}

}  // namespace spt

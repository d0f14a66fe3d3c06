// Node lists on the command line: "3,7,10-12" -> {3, 7, 10, 11, 12} (--nodes, --highlight,
// --select of reconstruct, icicle and augment).
#pragma once

#include <algorithm>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "spt/errors.hpp"

namespace spt {

// Sorted and unique. Every id must be < node_count (the default accepts any 32-bit id, for lists checked later).
// Throws spt::Error(kExitUsage) naming the list and the bad item.
inline std::vector<std::uint32_t> parse_node_list(const std::string& text, std::uint64_t node_count = std::uint64_t{1} << 32) {
    std::vector<std::uint32_t> nodes;
    std::stringstream stream(text);
    std::string item;
    auto number = [&](const std::string& digits) {  // decimal digits only (no sign, no blanks)
        if (digits.empty() || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
            throw std::invalid_argument(digits);
        return std::stoul(digits);
    };
    if (!text.empty() && text.back() == ',') fail(kExitUsage, "node list '" + text + "': an empty item");
    while (std::getline(stream, item, ',')) {
        const auto dash = item.find('-');
        unsigned long first = 0, last = 0;
        try {
            first = number(item.substr(0, dash));
            last = dash == std::string::npos ? first : number(item.substr(dash + 1));
        } catch (const std::logic_error&) {
            fail(kExitUsage, "node list '" + text + "': '" + item + "' is not a node id or range");
        }
        if (last < first) fail(kExitUsage, "node list '" + text + "': " + item + " is a reversed range");
        if (last >= node_count)
            fail(kExitUsage, "node list '" + text + "': " + item + " is not within 0.." + std::to_string(node_count - 1));
        for (unsigned long v = first; v <= last; ++v) nodes.push_back(std::uint32_t(v));
    }
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    return nodes;
}

}  // namespace spt

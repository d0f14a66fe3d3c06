// Concatenating per-node lists (branches, splines) into the channel-wide CSR arrays of the
// document, in node order, so that per-node results computed in parallel land deterministically.
#pragma once

#include <cstdint>
#include <vector>

namespace spt {

// Appends items whose points are [offsets[k], offsets[k+1]) of x/y/r to the flat arrays:
// out_offsets gets one end offset per item (rebased), out_x/y/r the points.
inline void append_csr_points(const std::vector<std::uint32_t>& offsets, const std::vector<float>& x,
                              const std::vector<float>& y, const std::vector<float>& r,
                              std::vector<std::uint32_t>& out_offsets, std::vector<float>& out_x,
                              std::vector<float>& out_y, std::vector<float>& out_r) {
    const auto base = static_cast<std::uint32_t>(out_x.size());
    for (std::size_t k = 1; k < offsets.size(); ++k) out_offsets.push_back(base + offsets[k]);
    out_x.insert(out_x.end(), x.begin(), x.end());
    out_y.insert(out_y.end(), y.begin(), y.end());
    out_r.insert(out_r.end(), r.begin(), r.end());
}

}  // namespace spt

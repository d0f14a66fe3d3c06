// Splines a packed SPLN stores once: a node's spline that is, control point for control point,
// one of its parent's splines is written as a reference to it (SPEC.md 5.5, form 2).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "spt/document.hpp"

namespace spt::detail {

// Per spline: 0 when its control points are stored, 1 + j when it equals spline j of its node's
// parent (the first such j): the same degree and the same quantized triples `q` (x, y, r per
// control point, in control-point order). The root's splines are always stored.
std::vector<std::uint32_t> shared_spline_sources(const std::vector<std::uint32_t>& parent, const Splines& s,
                                                 std::span<const std::int32_t> q);

}  // namespace spt::detail

#pragma once
// Checks the properties the paper's algorithm requires of a Berger–Colella hierarchy (§1):
// grids of one level do not overlap, refinement ratios are integers >= 2, no coarse cell is
// partially refined (fine boxes align to the ratio), and fine grids nest inside the next coarser
// level. Every violation names the file, level, grid indices and boxes.
//
// A leaf-only hierarchy (HierarchyKind::LeafOnly) need not nest: instead the levels together must
// cover the domain (where they overlap the finest wins), and a level may have no grids at all.
#include "amr/hierarchy.hpp"

#include <string>
#include <vector>

namespace amrvr::amr {

// All violations found (at most `max_messages`), empty when the hierarchy is valid.
[[nodiscard]] std::vector<std::string> find_violations(const Hierarchy& h,
                                                       std::size_t max_messages = 20);

// Throws DataError listing the violations, prefixed by the hierarchy's name.
void validate(const Hierarchy& h);

} // namespace amrvr::amr

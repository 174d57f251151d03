#pragma once
// The view-independent rendering-cost estimate of §3.3: a patch costs its cell count times the
// projected size of one of its cells. Ignoring perspective, a cell's projected size is its face
// area; we measure it in level-0 cell faces, so a level-0 cell costs 1 and a cell of level l
// costs 1 / ratio(0→l)². The unit does not depend on max_level or on the finest level, so costs of
// trees built with different level limits compare directly.
#include "amr/hierarchy.hpp"

#include <cstdint>

namespace amrvr::spatial {

// Cost of one cell of `level`.
[[nodiscard]] inline double cell_cost(const amr::Hierarchy& h, int level) {
  const double r = h.ratio_between(0, level);
  return 1.0 / (r * r);
}

// Cost of rendering `box` (in `level`'s index space).
[[nodiscard]] inline double patch_cost(const amr::Hierarchy& h, int level, const amr::Box& box) {
  return static_cast<double>(box.num_cells()) * cell_cost(h, level);
}

} // namespace amrvr::spatial

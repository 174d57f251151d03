#pragma once
// Small hierarchies for the plotfile, info and yt tests: mixed ratios (2 then 4), several grids
// per level, known cell values.
#include "amr/hierarchy.hpp"
#include "amr/memory_source.hpp"

#include <cmath>

namespace amrvr::test {

// Level 0: 8^3 in two grids; level 1 (ratio 2): two grids over 2..9; level 2 (ratio 4): two grids.
inline amr::Hierarchy mixed_ratio_hierarchy() {
  using amr::Box;
  amr::Hierarchy h;
  h.name = "mixed";
  h.fields = {"density", "temp"};
  h.time = 1.25;
  h.prob_lo = {-1.0, 0.0, 0.5};
  h.prob_hi = {1.0, 4.0, 2.5};
  amr::Level l0, l1, l2;
  l0.domain = {{0, 0, 0}, {7, 7, 7}};
  l0.ratio_to_next = 2;
  l0.grids = {{Box{{0, 0, 0}, {3, 7, 7}}, {}}, {Box{{4, 0, 0}, {7, 7, 7}}, {}}};
  l1.domain = {{0, 0, 0}, {15, 15, 15}};
  l1.ratio_to_next = 4;
  l1.grids = {{Box{{2, 2, 2}, {5, 9, 9}}, {}}, {Box{{6, 2, 2}, {9, 9, 9}}, {}}};
  l2.domain = {{0, 0, 0}, {63, 63, 63}};
  l2.grids = {{Box{{8, 8, 8}, {23, 23, 23}}, {}}, {Box{{24, 8, 12}, {31, 15, 19}}, {}}};
  h.levels = {l0, l1, l2};
  amr::fill_from_function(h, [](int c, const amr::Vec3d& p) {
    return c == 0 ? 1.0 + 0.5 * std::sin(3.0 * p[0]) * std::cos(2.0 * p[1]) + 0.1 * p[2]
                  : p[0] + 2.0 * p[1] + 3.0 * p[2];
  });
  return h;
}

} // namespace amrvr::test

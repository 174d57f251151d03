#pragma once
// Oracles shared by the CPU and GPU renderer tests: a small hand-built hierarchy, a slab-test path
// length and brute-force cell lookup independent of the renderers' code, a flat transfer function.
#include "amr/hierarchy.hpp"
#include "amr/memory_source.hpp"
#include "amr/validate.hpp"
#include "render/camera.hpp"
#include "render/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace amrvr::test {

// Three levels with ratios 2 then 4 over [-1, 1] x [0, 1.5] x [0.5, 2.5] (cells of 0.25 at level
// 0), two grids on level 0, two on level 1 and three on level 2 (one crossing the two level-1
// grids, one 4x4x4 grid), field "density".
inline amr::Hierarchy multi_level_hierarchy() {
  amr::Hierarchy h;
  h.name = "test:multi-level";
  h.fields = {"density"};
  h.prob_lo = {-1.0, 0.0, 0.5};
  h.prob_hi = {1.0, 1.5, 2.5};
  amr::Level l0, l1, l2;
  l0.domain = {{0, 0, 0}, {7, 5, 7}};
  l0.ratio_to_next = 2;
  l0.grids = {{{{0, 0, 0}, {3, 5, 7}}, {}}, {{{4, 0, 0}, {7, 5, 7}}, {}}};
  l1.domain = l0.domain.refine(2);
  l1.ratio_to_next = 4;
  l1.grids = {{{{2, 2, 2}, {7, 9, 9}}, {}}, {{{8, 2, 4}, {13, 7, 11}}, {}}};
  l2.domain = l1.domain.refine(4);
  l2.grids = {{{{12, 12, 12}, {27, 27, 23}}, {}},
              {{{28, 12, 16}, {35, 19, 23}}, {}},
              {{{40, 20, 40}, {43, 23, 43}}, {}}};
  h.levels = {l0, l1, l2};
  amr::validate(h);
  return h;
}

// One colour (0.2, 0.5, 0.9) and opacity alpha per reference length over [vmin, vmax].
inline render::TransferFunction flat_tf(double alpha, double vmin = 0.0, double vmax = 10.0) {
  return render::TransferFunction({{0.0, {0.2, 0.5, 0.9, alpha}}}, vmin, vmax,
                                  render::TfScale::Linear);
}

// Length of the ray's part inside the box [lo, hi] for t >= ray.t_min (slab test, independent of
// the renderer's code).
inline double path_length(const render::Ray& ray, const amr::Vec3d& lo, const amr::Vec3d& hi) {
  double t0 = ray.t_min, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (ray.dir[a] == 0.0) {
      if (ray.origin[a] < lo[a] || ray.origin[a] >= hi[a]) return 0.0;
      continue;
    }
    double ta = (lo[a] - ray.origin[a]) / ray.dir[a], tb = (hi[a] - ray.origin[a]) / ray.dir[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return std::max(0.0, t1 - t0);
}

// The value of the finest cell covering world point p (brute force over all grids).
inline double finest_value(const amr::Hierarchy& h, const amr::Vec3d& p, int max_level = -1) {
  const int top = max_level < 0 ? h.finest_level() : max_level;
  for (int l = top; l >= 0; --l) {
    const auto& lev = h.levels[static_cast<std::size_t>(l)];
    for (std::size_t g = 0; g < lev.grids.size(); ++g) {
      const auto [lo, hi] = h.world_bounds(l, lev.grids[g].box);
      if (p[0] < lo[0] || p[0] >= hi[0] || p[1] < lo[1] || p[1] >= hi[1] || p[2] < lo[2] ||
          p[2] >= hi[2])
        continue;
      const amr::Vec3d dx = h.cell_size(l);
      amr::IntVect c{};
      for (int a = 0; a < 3; ++a)
        c[a] = std::clamp(lev.domain.lo[a] +
                              static_cast<int>(std::floor((p[a] - h.prob_lo[a]) / dx[a])),
                          lev.grids[g].box.lo[a], lev.grids[g].box.hi[a]);
      const auto data = h.source()->read({l, static_cast<int>(g)}, 0);
      return data[static_cast<std::size_t>(lev.grids[g].box.offset(c))];
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

} // namespace amrvr::test

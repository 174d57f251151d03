#pragma once
// The one-cell ghost layer of a grid (issue 17): the rule by which linear sampling continues a
// grid's values across its faces, so that trilinear interpolation on the grid plus its layer is
// one continuous function over each level. The slicer's images hold it (GridResidency) and the
// exact CPU renderer samples it (render_cpu), so both reconstruct the same field.
//
// A ghost cell (a cell of grid.box.grow(1) outside the grid) takes, in this order:
//   1. the value of the same-level grid that holds it;
//   2. inside the level's domain, trilinear interpolation of the next coarser level's cell
//      centres at its centre (coarse cells covered by finer levels hold the averaged-down values
//      the file holds; a coarse cell that no grid of its level holds is itself interpolated from
//      the level below it, and so on), the coarse index clamped to the coarse domain;
//   3. outside the domain, the value of the cell it clamps to (clamp to the domain's edge).
// Where no level holds data at all (a level 0 that does not cover its domain), the grid's own
// nearest cell stands in, which is the clamp-to-edge the slicer used before ghost layers.
//
// Every ghost cell's value depends only on the cell and the hierarchy, not on which grid asks,
// so neighbouring grids interpolate the same values across their shared face. Linear fields are
// reproduced exactly wherever no clamp applies: beyond one level-0 cell from the domain's edge.
#include "amr/box.hpp"
#include "amr/box_index.hpp"
#include "amr/grid_cache.hpp"
#include "amr/hierarchy.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <span>
#include <vector>

namespace amrvr::amr {

// The box a grid's values cover once its ghost layer is added.
[[nodiscard]] inline Box ghosted_box(const Box& grid_box) {
  return grid_box.grow(1);
}

// Trilinear interpolation of cell-centred `values` (x fastest over `box`, a grid's values with or
// without its ghost layer) at `x` in the level's index coordinates (cell i spans [i, i + 1), its
// centre at i + 0.5), clamped to the box's outermost centres. The CPU renderer's linear sampling;
// slice.frag's field_at is its float32 twin.
[[nodiscard]] inline double trilinear(const Box& box, std::span<const double> values,
                                      const Vec3d& x) {
  int i0[3], i1[3];
  double w[3];
  for (int a = 0; a < 3; ++a) {
    const double lo = box.lo[a], hi = box.hi[a];
    const double gc = std::clamp(x[a] - 0.5, lo, hi);
    double f = std::floor(gc);
    if (f >= hi && hi > lo) f = hi - 1;
    i0[a] = static_cast<int>(f);
    i1[a] = std::min(i0[a] + 1, box.hi[a]);
    w[a] = gc - f;
  }
  auto v = [&](int cx, int cy, int cz) {
    return values[static_cast<std::size_t>(box.offset({cx, cy, cz}))];
  };
  const double c00 =
      v(i0[0], i0[1], i0[2]) + w[0] * (v(i1[0], i0[1], i0[2]) - v(i0[0], i0[1], i0[2]));
  const double c10 =
      v(i0[0], i1[1], i0[2]) + w[0] * (v(i1[0], i1[1], i0[2]) - v(i0[0], i1[1], i0[2]));
  const double c01 =
      v(i0[0], i0[1], i1[2]) + w[0] * (v(i1[0], i0[1], i1[2]) - v(i0[0], i0[1], i1[2]));
  const double c11 =
      v(i0[0], i1[1], i1[2]) + w[0] * (v(i1[0], i1[1], i1[2]) - v(i0[0], i1[1], i1[2]));
  const double c0 = c00 + w[1] * (c10 - c00);
  const double c1 = c01 + w[1] * (c11 - c01);
  return c0 + w[2] * (c1 - c0);
}

class GhostFiller {
public:
  // Grid data (the grid itself, neighbours, coarser levels) is read through `cache`, which
  // must outlive the filler. Builds one BoxIndex per level: the fill looks up only the grids
  // near the one it fills, never all of them.
  GhostFiller(const Hierarchy& h, int component, GridCache& cache);

  // The grid's values over ghosted_box(grid box), x fastest. Thread-safe.
  [[nodiscard]] std::vector<double> fill(GridRef grid) const;

private:
  struct Source;
  // Trilinear at `x` in the level's cell-centre coordinates from the grids `near`; `found`
  // turns false where some corner has no data on any level.
  [[nodiscard]] double interpolate(int level, const Vec3d& x, const std::vector<Source>& near,
                                   bool& found) const;
  [[nodiscard]] double cell_value(int level, const IntVect& cell, const std::vector<Source>& near,
                                  bool& found) const;
  // The level's grids that intersect `region`, with their data.
  [[nodiscard]] std::vector<Source> sources(int level, const Box& region) const;
  // The level's grids that hold the interpolation stencil of `x`.
  [[nodiscard]] std::vector<Source> near_of(int level, const Vec3d& x) const;

  const Hierarchy& h_;
  int component_;
  GridCache& cache_;
  std::vector<BoxIndex> index_; // per level
};

} // namespace amrvr::amr

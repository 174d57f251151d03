// The one-cell ghost layer of a grid (see ghost_layer.hpp).
#include "amr/ghost_layer.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace amrvr::amr {

struct GhostFiller::Source {
  Box box;
  std::shared_ptr<const GridData> data;
};

namespace {

IntVect clamp_into(const IntVect& c, const Box& b) {
  return {std::clamp(c[0], b.lo[0], b.hi[0]), std::clamp(c[1], b.lo[1], b.hi[1]),
          std::clamp(c[2], b.lo[2], b.hi[2])};
}

} // namespace

GhostFiller::GhostFiller(const Hierarchy& h, int component, GridCache& cache)
    : h_(h), component_(component), cache_(cache) {
  index_.reserve(h.levels.size());
  for (const Level& level : h.levels)
    index_.emplace_back(level.boxes());
}

std::vector<GhostFiller::Source> GhostFiller::sources(int level, const Box& region) const {
  std::vector<Source> out;
  for (const int i : index_[static_cast<std::size_t>(level)].intersecting(region)) {
    const GridRef ref{level, i};
    const Box& box = h_.grid(ref).box;
    auto data = cache_.get(ref, component_);
    if (static_cast<std::int64_t>(data->size()) != box.num_cells())
      throw DataError(h_.name + ": level " + std::to_string(level) + " grid " + std::to_string(i) +
                      ": expected " + std::to_string(box.num_cells()) + " values, got " +
                      std::to_string(data->size()));
    out.push_back({box, std::move(data)});
  }
  return out;
}

double GhostFiller::cell_value(int level, const IntVect& cell, const std::vector<Source>& near,
                               bool& found) const {
  for (const Source& s : near)
    if (s.box.contains(cell)) return (*s.data)[static_cast<std::size_t>(s.box.offset(cell))];
  // No grid of this level holds the cell (`near` holds every grid that could): the level below
  // stands in, at the cell's centre. Rare (fine grids nested with less than a coarse cell to
  // spare), so its grids are looked up per cell.
  if (level == 0) {
    found = false;
    return 0.0;
  }
  const int r = h_.levels[static_cast<std::size_t>(level) - 1].ratio_to_next;
  Vec3d x{};
  for (int a = 0; a < 3; ++a)
    x[a] = (cell[a] + 0.5) / r - 0.5;
  return interpolate(level - 1, x, near_of(level - 1, x), found);
}

std::vector<GhostFiller::Source> GhostFiller::near_of(int level, const Vec3d& x) const {
  const Box& dom = h_.levels[static_cast<std::size_t>(level)].domain;
  Box stencil;
  for (int a = 0; a < 3; ++a) {
    stencil.lo[a] = std::clamp(static_cast<int>(std::floor(x[a])), dom.lo[a], dom.hi[a]);
    stencil.hi[a] = std::min(stencil.lo[a] + 1, dom.hi[a]);
  }
  return sources(level, stencil);
}

double GhostFiller::interpolate(int level, const Vec3d& x, const std::vector<Source>& near,
                                bool& found) const {
  // x in the level's cell-centre coordinates (cell i's centre at i), clamped to the domain's
  // outermost centres: clamp to the edge.
  const Box& dom = h_.levels[static_cast<std::size_t>(level)].domain;
  IntVect i0{}, i1{};
  double w[3];
  for (int a = 0; a < 3; ++a) {
    const double lo = dom.lo[a], hi = dom.hi[a];
    const double xc = std::clamp(x[a], lo, hi);
    double f = std::floor(xc);
    if (f >= hi && hi > lo) f = hi - 1;
    i0[a] = static_cast<int>(f);
    i1[a] = std::min(i0[a] + 1, dom.hi[a]);
    w[a] = xc - f;
  }
  // Corners of zero weight are not read, so a point on a coarse centre plane needs no grid
  // beyond it.
  double sum = 0.0;
  for (int k = 0; k < 8; ++k) {
    double weight = 1.0;
    IntVect c{};
    for (int a = 0; a < 3; ++a) {
      const bool upper = ((k >> a) & 1) != 0;
      weight *= upper ? w[a] : 1.0 - w[a];
      c[a] = upper ? i1[a] : i0[a];
    }
    if (weight == 0.0) continue;
    sum += weight * cell_value(level, c, near, found);
    if (!found) return 0.0;
  }
  return sum;
}

std::vector<double> GhostFiller::fill(GridRef grid) const {
  const Box box = h_.grid(grid).box;
  const Box g = ghosted_box(box);
  const Level& lev = h_.levels[static_cast<std::size_t>(grid.level)];
  std::vector<double> out(static_cast<std::size_t>(g.num_cells()),
                          std::numeric_limits<double>::quiet_NaN());
  std::vector<char> have(out.size(), 0);
  // 1. The grid itself and its same-level neighbours, box by box.
  for (const Source& s : sources(grid.level, g)) {
    const Box r = s.box.intersect(g);
    for (int z = r.lo[2]; z <= r.hi[2]; ++z)
      for (int y = r.lo[1]; y <= r.hi[1]; ++y) {
        const double* src = s.data->data() + s.box.offset({r.lo[0], y, z});
        const auto dst = static_cast<std::size_t>(g.offset({r.lo[0], y, z}));
        std::copy(src, src + r.length(0), out.begin() + static_cast<std::ptrdiff_t>(dst));
        std::fill_n(have.begin() + static_cast<std::ptrdiff_t>(dst), r.length(0), char{1});
      }
  }
  // 2. Ghost cells inside the domain that no grid of this level holds: the coarser level.
  const Box inner = g.intersect(lev.domain);
  std::vector<Source> coarse;
  bool coarse_looked_up = false;
  int r = 1;
  if (grid.level > 0) r = h_.levels[static_cast<std::size_t>(grid.level) - 1].ratio_to_next;
  for (int z = inner.lo[2]; z <= inner.hi[2]; ++z)
    for (int y = inner.lo[1]; y <= inner.hi[1]; ++y)
      for (int x = inner.lo[0]; x <= inner.hi[0]; ++x) {
        const auto o = static_cast<std::size_t>(g.offset({x, y, z}));
        if (have[o] != 0) continue;
        bool found = grid.level > 0;
        double v = 0.0;
        if (found) {
          if (!coarse_looked_up) {
            // Every coarse cell whose centre brackets a ghost cell's centre.
            coarse = sources(grid.level - 1, g.coarsen(r).grow(1));
            coarse_looked_up = true;
          }
          const Vec3d xc{(x + 0.5) / r - 0.5, (y + 0.5) / r - 0.5, (z + 0.5) / r - 0.5};
          v = interpolate(grid.level - 1, xc, coarse, found);
        }
        if (!found) v = out[static_cast<std::size_t>(g.offset(clamp_into({x, y, z}, box)))];
        out[o] = v;
        have[o] = 1;
      }
  // 3. Outside the domain: the cell each one clamps to (inside `inner`, filled above).
  if (!lev.domain.contains(g))
    for (int z = g.lo[2]; z <= g.hi[2]; ++z)
      for (int y = g.lo[1]; y <= g.hi[1]; ++y)
        for (int x = g.lo[0]; x <= g.hi[0]; ++x) {
          const IntVect c{x, y, z};
          if (inner.contains(c)) continue;
          out[static_cast<std::size_t>(g.offset(c))] =
              out[static_cast<std::size_t>(g.offset(clamp_into(c, inner)))];
        }
  return out;
}

} // namespace amrvr::amr

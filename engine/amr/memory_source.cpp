#include "amr/memory_source.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <memory>

namespace amrvr::amr {

std::vector<double> MemorySource::read(GridRef grid, int component) const {
  AMRVR_ASSERT(grid.level >= 0 && static_cast<std::size_t>(grid.level) < data_.size());
  const auto& lev = data_[static_cast<std::size_t>(grid.level)];
  AMRVR_ASSERT(grid.index >= 0 && static_cast<std::size_t>(grid.index) < lev.size());
  const auto& comps = lev[static_cast<std::size_t>(grid.index)];
  AMRVR_ASSERT(component >= 0 && static_cast<std::size_t>(component) < comps.size());
  return comps[static_cast<std::size_t>(component)];
}

void fill_from_function(Hierarchy& h, const CellFunction& f) {
  MemorySource::Data data(h.levels.size());
  const int ncomp = static_cast<int>(h.fields.size());
  for (int l = 0; l < h.num_levels(); ++l) {
    auto& lev = h.levels[static_cast<std::size_t>(l)];
    const Vec3d dx = h.cell_size(l);
    auto& out = data[static_cast<std::size_t>(l)];
    out.resize(lev.grids.size());
    for (std::size_t g = 0; g < lev.grids.size(); ++g) {
      Grid& grid = lev.grids[g];
      const Box& b = grid.box;
      out[g].assign(static_cast<std::size_t>(ncomp), {});
      grid.ranges.assign(static_cast<std::size_t>(ncomp), {});
      for (int c = 0; c < ncomp; ++c) {
        auto& v = out[g][static_cast<std::size_t>(c)];
        v.reserve(static_cast<std::size_t>(b.num_cells()));
        for (int k = b.lo[2]; k <= b.hi[2]; ++k)
          for (int j = b.lo[1]; j <= b.hi[1]; ++j)
            for (int i = b.lo[0]; i <= b.hi[0]; ++i) {
              const Vec3d p{h.prob_lo[0] + (i - lev.domain.lo[0] + 0.5) * dx[0],
                            h.prob_lo[1] + (j - lev.domain.lo[1] + 0.5) * dx[1],
                            h.prob_lo[2] + (k - lev.domain.lo[2] + 0.5) * dx[2]};
              v.push_back(f(c, p));
            }
        const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
        grid.ranges[static_cast<std::size_t>(c)] = {*mn, *mx};
      }
    }
  }
  h.set_source(std::make_shared<MemorySource>(std::move(data)));
}

} // namespace amrvr::amr

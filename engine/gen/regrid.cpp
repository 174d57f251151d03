#include "gen/regrid.hpp"

#include "amr/box_index.hpp"
#include "core/error.hpp"
#include "gen/berger_rigoutsos.hpp"
#include "gen/tagging.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace amrvr::gen {
namespace {

using amr::Box;
using amr::IntVect;

bool lex_less(const Box& a, const Box& b) {
  for (int d = 2; d >= 0; --d)
    if (a.lo[d] != b.lo[d]) return a.lo[d] < b.lo[d];
  for (int d = 2; d >= 0; --d)
    if (a.hi[d] != b.hi[d]) return a.hi[d] < b.hi[d];
  return false;
}

int entry(const std::vector<int>& v, int l) {
  return v[static_cast<std::size_t>(std::min<int>(l, static_cast<int>(v.size()) - 1))];
}

void check_options(const RegridOptions& o) {
  for (int d = 0; d < 3; ++d)
    if (o.base_cells[d] < 1)
      throw DataError("gen: base_cells[" + std::to_string(d) + "] is " +
                      std::to_string(o.base_cells[d]) + ", must be >= 1");
  const double dx0 = (o.prob_hi[0] - o.prob_lo[0]) / o.base_cells[0];
  for (int d = 0; d < 3; ++d) {
    const double dxd = (o.prob_hi[d] - o.prob_lo[d]) / o.base_cells[d];
    if (!(dxd > 0) || std::abs(dxd - dx0) > 1e-12 * dx0)
      throw DataError("gen: cells are not cubes: dx[" + std::to_string(d) +
                      "] = " + std::to_string(dxd) + ", dx[0] = " + std::to_string(dx0));
  }
  if (o.max_grid_size.empty()) throw DataError("gen: max_grid_size is empty");
  for (int m : o.max_grid_size)
    if (m < 1) throw DataError("gen: max_grid_size " + std::to_string(m) + " must be >= 1");
  for (std::size_t l = 0; l < o.ratios.size(); ++l) {
    const int r = o.ratios[l];
    if (r < 2) throw DataError("gen: ratio " + std::to_string(r) + " must be >= 2");
    const int m = entry(o.max_grid_size, static_cast<int>(l) + 1);
    if (m % r != 0)
      throw DataError("gen: max_grid_size " + std::to_string(m) + " of level " +
                      std::to_string(l + 1) + " is not a multiple of its ratio " +
                      std::to_string(r));
  }
  if (o.blocking_factor > 0) {
    for (std::size_t l = 0; l < o.ratios.size(); ++l) {
      const int r = o.ratios[l];
      const int m = entry(o.max_grid_size, static_cast<int>(l) + 1);
      if (o.blocking_factor % r != 0 || m % o.blocking_factor != 0)
        throw DataError("gen: blocking_factor " + std::to_string(o.blocking_factor) +
                        " must be a multiple of ratio " + std::to_string(r) +
                        " and divide max_grid_size " + std::to_string(m) + " of level " +
                        std::to_string(l + 1));
    }
    if (!o.ratios.empty()) {
      const int c0 = o.blocking_factor / o.ratios[0];
      for (int d = 0; d < 3; ++d)
        if (o.base_cells[d] % c0 != 0 || entry(o.max_grid_size, 0) % c0 != 0)
          throw DataError(
              "gen: base_cells[" + std::to_string(d) + "] = " + std::to_string(o.base_cells[d]) +
              " and max_grid_size " + std::to_string(entry(o.max_grid_size, 0)) +
              " of level 0 must be multiples of blocking_factor / ratio = " + std::to_string(c0));
    }
  }
  if (o.n_error_buf < 0 || o.n_proper < 0 || o.min_width < 1 || !(o.efficiency > 0) ||
      o.efficiency > 1)
    throw DataError("gen: n_error_buf, n_proper must be >= 0, min_width >= 1, efficiency in (0,1]");
}

// Bounding box of the points of [begin, end) inside `clip`.
Box bound_inside(const std::vector<IntVect>& p, std::size_t begin, std::size_t end,
                 const Box& clip) {
  Box b;
  for (std::size_t i = begin; i < end; ++i)
    if (clip.contains(p[i])) b = b.hull(Box{p[i], p[i]});
  return b;
}

} // namespace

std::vector<Box> chop(const Box& box, int max_size, int align) {
  AMRVR_ASSERT(align >= 1 && max_size >= align && !box.empty());
  AMRVR_ASSERT(box.aligned_to({align, align, align}));
  // Per axis: the cut positions, in units of `align`.
  std::array<std::vector<int>, 3> edges;
  for (int d = 0; d < 3; ++d) {
    const int lo = Box::floor_div(box.lo[d], align);
    const int units = box.length(d) / align;
    const int max_units = max_size / align;
    const int pieces = (units + max_units - 1) / max_units;
    auto& e = edges[static_cast<std::size_t>(d)];
    e.push_back(lo);
    for (int p = 0; p < pieces; ++p)
      e.push_back(e.back() + units / pieces + (p < units % pieces ? 1 : 0));
  }
  std::vector<Box> out;
  const auto &ex = edges[0], &ey = edges[1], &ez = edges[2];
  for (std::size_t k = 0; k + 1 < ez.size(); ++k)
    for (std::size_t j = 0; j + 1 < ey.size(); ++j)
      for (std::size_t i = 0; i + 1 < ex.size(); ++i)
        out.push_back({{ex[i] * align, ey[j] * align, ez[k] * align},
                       {ex[i + 1] * align - 1, ey[j + 1] * align - 1, ez[k + 1] * align - 1}});
  return out;
}

std::vector<Flags> nesting_masks(const std::vector<Box>& grids, const Box& domain, int n_proper) {
  std::vector<Flags> masks;
  masks.reserve(grids.size());
  const amr::BoxIndex index(grids);
  for (const Box& b : grids) {
    const Box g = b.grow(n_proper).intersect(domain);
    Flags cover(static_cast<std::size_t>(g.num_cells()), 0);
    for (int j : index.intersecting(g)) {
      const Box c = g.intersect(grids[static_cast<std::size_t>(j)]);
      for (int z = c.lo[2]; z <= c.hi[2]; ++z)
        for (int y = c.lo[1]; y <= c.hi[1]; ++y) {
          const std::int64_t o = g.offset({c.lo[0], y, z});
          std::fill_n(cover.begin() + o, c.length(0), std::uint8_t{1});
        }
    }
    if (n_proper > 0)
      for (int d = 0; d < 3; ++d)
        morph_axis(cover, g.size(), d, n_proper, Morph::Erode);
    Flags m;
    m.reserve(static_cast<std::size_t>(b.num_cells()));
    for (int z = b.lo[2]; z <= b.hi[2]; ++z)
      for (int y = b.lo[1]; y <= b.hi[1]; ++y)
        for (int x = b.lo[0]; x <= b.hi[0]; ++x)
          m.push_back(cover[static_cast<std::size_t>(g.offset({x, y, z}))]);
    masks.push_back(std::move(m));
  }
  return masks;
}

std::vector<Box> boxes_of_mask(const Flags& mask, const Box& box) {
  AMRVR_ASSERT(static_cast<std::int64_t>(mask.size()) == box.num_cells());
  std::vector<IntVect> pts;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z)
    for (int y = box.lo[1]; y <= box.hi[1]; ++y)
      for (int x = box.lo[0]; x <= box.hi[0]; ++x)
        if (mask[static_cast<std::size_t>(box.offset({x, y, z}))]) pts.push_back({x, y, z});
  if (static_cast<std::int64_t>(pts.size()) == box.num_cells()) return {box};
  return berger_rigoutsos(std::move(pts), {1.0, 1});
}

namespace {

// Block size, in cells of level l, of the clustering from level l to l+1.
int block_size(const RegridOptions& o, int l) {
  return o.blocking_factor > 0 ? o.blocking_factor / o.ratios[static_cast<std::size_t>(l)] : 1;
}

} // namespace

amr::Hierarchy build_hierarchy(const RegridOptions& o, const Tagger& tagger) {
  check_options(o);
  amr::Hierarchy h;
  h.prob_lo = o.prob_lo;
  h.prob_hi = o.prob_hi;
  {
    amr::Level base;
    base.domain = Box::from_size({0, 0, 0}, o.base_cells);
    const int align = o.ratios.empty() ? 1 : block_size(o, 0);
    for (const Box& b : chop(base.domain, entry(o.max_grid_size, 0), align))
      base.grids.push_back({b, {}});
    h.levels.push_back(std::move(base));
  }
  for (int l = 0; l < static_cast<int>(o.ratios.size()); ++l) {
    const int r = o.ratios[static_cast<std::size_t>(l)];
    const int c = block_size(o, l);
    const Box domain = h.levels.back().domain;
    std::vector<Box> boxes;
    for (const auto& g : h.levels.back().grids)
      boxes.push_back(g.box);
    const LevelGeometry geom{h.prob_lo, h.cell_size(l)};

    // Tags that may be refined: buffered, restricted to the proper nesting region, then taken
    // per block (a block is nested when all its cells are, so refining it keeps nesting).
    const std::vector<Flags> masks = nesting_masks(boxes, domain, o.n_proper);
    std::vector<Flags> block_masks;
    std::vector<IntVect> points;
    for (std::size_t g = 0; g < boxes.size(); ++g) {
      const Box& b = boxes[g];
      AMRVR_ASSERT(b.aligned_to({c, c, c}));
      const Box bb = b.coarsen(c);
      const Box region = b.grow(o.n_error_buf).intersect(domain);
      Flags flags = tagger(l, geom, region);
      AMRVR_ASSERT(static_cast<std::int64_t>(flags.size()) == region.num_cells());
      flags = buffer_flags(flags, region, o.n_error_buf);
      const Flags& mask = masks[g];
      Flags nested(static_cast<std::size_t>(bb.num_cells()), 1);
      Flags tagged(static_cast<std::size_t>(bb.num_cells()), 0);
      for (int z = b.lo[2]; z <= b.hi[2]; ++z)
        for (int y = b.lo[1]; y <= b.hi[1]; ++y)
          for (int x = b.lo[0]; x <= b.hi[0]; ++x) {
            const auto k = static_cast<std::size_t>(
                bb.offset({Box::floor_div(x, c), Box::floor_div(y, c), Box::floor_div(z, c)}));
            if (!mask[static_cast<std::size_t>(b.offset({x, y, z}))]) nested[k] = 0;
            if (flags[static_cast<std::size_t>(region.offset({x, y, z}))]) tagged[k] = 1;
          }
      for (int z = bb.lo[2]; z <= bb.hi[2]; ++z)
        for (int y = bb.lo[1]; y <= bb.hi[1]; ++y)
          for (int x = bb.lo[0]; x <= bb.hi[0]; ++x) {
            const auto k = static_cast<std::size_t>(bb.offset({x, y, z}));
            if (tagged[k] && nested[k]) points.push_back({x, y, z});
          }
      block_masks.push_back(std::move(nested));
    }
    if (points.empty()) break;

    std::vector<Box> nest;
    for (std::size_t g = 0; g < boxes.size(); ++g)
      for (const Box& b : boxes_of_mask(block_masks[g], boxes[g].coarsen(c)))
        nest.push_back(b);
    const amr::BoxIndex nest_index(nest);

    // Cluster, then clip each cluster to the nesting region: a cluster box may span blocks that
    // are not nested even though all its tags are.
    std::vector<Box> coarse;
    const int min_width = std::max(1, (o.min_width + c - 1) / c);
    for (const Cluster& cl : cluster_points(points, {o.efficiency, min_width})) {
      const std::vector<int> hit = nest_index.intersecting(cl.box);
      const bool inside = std::any_of(hit.begin(), hit.end(), [&](int n) {
        return nest[static_cast<std::size_t>(n)].contains(cl.box);
      });
      if (inside) {
        coarse.push_back(cl.box);
        continue;
      }
      for (int n : hit) {
        const Box piece = bound_inside(points, cl.begin, cl.end,
                                       cl.box.intersect(nest[static_cast<std::size_t>(n)]));
        if (!piece.empty()) coarse.push_back(piece);
      }
    }

    amr::Level fine;
    fine.domain = domain.refine(r);
    std::vector<Box> fine_boxes;
    const int max_size = entry(o.max_grid_size, l + 1);
    for (const Box& b : coarse)
      for (const Box& piece : chop(b.refine(c * r), max_size, c * r))
        fine_boxes.push_back(piece);
    std::sort(fine_boxes.begin(), fine_boxes.end(), lex_less);
    for (const Box& b : fine_boxes)
      fine.grids.push_back({b, {}});
    h.levels.back().ratio_to_next = r;
    h.levels.push_back(std::move(fine));
  }
  return h;
}

} // namespace amrvr::gen

#include "io/athena/athena_writer.hpp"

#include "core/error.hpp"
#include "io/hdf5/hdf5_file.hpp"

#include <string>
#include <vector>

namespace amrvr::io {
namespace {

std::string cells_text(const amr::IntVect& n) {
  return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

} // namespace

void write_athena(const amr::Hierarchy& h, const std::filesystem::path& path, bool float32) {
  const std::string file = path.string() + ": ";
  if (h.kind != amr::HierarchyKind::LeafOnly)
    throw DataError(file + "an Athena++ file holds leaves only; " + h.name + " is nested");
  if (h.levels.empty() || h.num_grids() == 0)
    throw DataError(file + h.name + " has no grids to write");
  amr::IntVect size{0, 0, 0};
  for (const auto& level : h.levels)
    if (!level.grids.empty()) {
      size = level.grids.front().box.size();
      break;
    }
  const amr::Box& d0 = h.levels[0].domain;
  if (d0.lo != amr::IntVect{0, 0, 0} || !d0.aligned_to(size))
    throw DataError(file + "level 0's domain " + d0.str() +
                    " must start at 0 and hold whole blocks of " + cells_text(size));
  std::vector<std::int64_t> levels, locations;
  std::vector<std::vector<double>> faces(3);
  std::vector<double> data;
  const auto nb = static_cast<std::int64_t>(h.num_grids());
  const std::int64_t block_cells = std::int64_t{size[0]} * size[1] * size[2];
  data.reserve(static_cast<std::size_t>(nb * block_cells) * h.fields.size());
  for (int l = 0; l < h.num_levels(); ++l) {
    const amr::Level& level = h.levels[static_cast<std::size_t>(l)];
    if (l < h.finest_level() && level.ratio_to_next != 2)
      throw DataError(file + "Athena++ refines by 2; level " + std::to_string(l) + " of " + h.name +
                      " by " + std::to_string(level.ratio_to_next));
    for (const amr::Grid& g : level.grids) {
      if (g.box.size() != size || !g.box.aligned_to(size))
        throw DataError(file + "Athena++ blocks are all " + cells_text(size) +
                        " cells on a lattice of that size; level " + std::to_string(l) + " of " +
                        h.name + " has " + g.box.str());
      levels.push_back(l);
      const auto [lo, hi] = h.world_bounds(l, g.box);
      const amr::Vec3d dx = h.cell_size(l);
      for (int d = 0; d < 3; ++d) {
        locations.push_back(g.box.lo[d] / size[d]);
        for (int i = 0; i <= size[d]; ++i)
          faces[static_cast<std::size_t>(d)].push_back(i == size[d] ? hi[d] : lo[d] + i * dx[d]);
      }
    }
  }
  // [nvar][nb][nx3][nx2][nx1]: each variable's blocks in the order written above.
  for (int c = 0; c < static_cast<int>(h.fields.size()); ++c)
    for (int l = 0; l < h.num_levels(); ++l)
      for (int i = 0; i < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size());
           ++i) {
        const std::vector<double> v = h.source()->read({l, i}, c);
        data.insert(data.end(), v.begin(), v.end());
      }
  hdf5::Writer w(path);
  w.attribute("/", "NumMeshBlocks", nb);
  w.attribute("/", "MeshBlockSize", std::vector<std::int64_t>{size[0], size[1], size[2]});
  const amr::IntVect root = d0.size();
  w.attribute("/", "RootGridSize", std::vector<std::int64_t>{root[0], root[1], root[2]});
  for (int d = 0; d < 3; ++d)
    w.attribute("/", "RootGridX" + std::to_string(d + 1),
                std::vector<double>{h.prob_lo[d], h.prob_hi[d], 1.0});
  w.attribute("/", "MaxLevel", std::int64_t{h.finest_level()});
  w.attribute("/", "Time", h.time);
  w.attribute("/", "Coordinates", std::string("cartesian"));
  w.attribute("/", "DatasetNames", std::vector<std::string>{"prim"});
  w.attribute("/", "NumVariables", std::vector<std::int64_t>{std::int64_t(h.fields.size())});
  w.attribute("/", "VariableNames", h.fields);
  w.ints("Levels", levels);
  w.ints("LogicalLocations", locations, {nb, 3});
  for (int d = 0; d < 3; ++d)
    w.reals("x" + std::to_string(d + 1) + "f", faces[static_cast<std::size_t>(d)], float32,
            {nb, size[d] + 1});
  w.reals("prim", data, float32,
          {static_cast<std::int64_t>(h.fields.size()), nb, size[2], size[1], size[0]});
}

} // namespace amrvr::io

#include "io/flash/flash_writer.hpp"

#include "io/hdf5/hdf5_file.hpp"

#include <array>
#include <cstdint>

namespace amrvr::io {
namespace {

struct Block {
  int level;
  amr::Vec3d lo, hi;
  std::int64_t parent; // 0-based, -1 for none
  std::array<std::int64_t, 8> children{-1, -1, -1, -1, -1, -1, -1, -1};
};

// Depth first, children x fastest, as PARAMESH numbers them.
std::int64_t add(const FlashOctree& t, std::vector<Block>& out, int level, const amr::Vec3d& lo,
                 const amr::Vec3d& hi, std::int64_t parent) {
  const auto i = static_cast<std::int64_t>(out.size());
  out.push_back({level, lo, hi, parent});
  if (level < t.max_level && t.refine && t.refine(level, lo, hi)) {
    const amr::Vec3d mid = 0.5 * (lo + hi);
    for (int k = 0; k < 8; ++k) {
      amr::Vec3d clo, chi;
      for (int d = 0; d < 3; ++d) {
        const bool upper = ((k >> d) & 1) != 0;
        clo[d] = upper ? mid[d] : lo[d];
        chi[d] = upper ? hi[d] : mid[d];
      }
      const std::int64_t c = add(t, out, level + 1, clo, chi, i);
      out[static_cast<std::size_t>(i)].children[static_cast<std::size_t>(k)] = c;
    }
  }
  return i;
}

} // namespace

void write_flash(const FlashOctree& t, const std::filesystem::path& path, bool as_float32) {
  std::vector<Block> blocks;
  const amr::Vec3d root =
      (t.hi - t.lo) / amr::Vec3d(t.root_blocks[0], t.root_blocks[1], t.root_blocks[2]);
  for (int k = 0; k < t.root_blocks[2]; ++k)
    for (int j = 0; j < t.root_blocks[1]; ++j)
      for (int i = 0; i < t.root_blocks[0]; ++i) {
        const amr::Vec3d lo = t.lo + root * amr::Vec3d(i, j, k);
        (void)add(t, blocks, 0, lo, lo + root, -1);
      }
  const auto nb = static_cast<std::int64_t>(blocks.size());
  std::vector<std::int64_t> level, node, gid;
  std::vector<double> bbox, size, centre;
  for (const Block& b : blocks) {
    level.push_back(b.level + 1);
    const bool leaf = b.children[0] < 0;
    bool grandchildren = false;
    for (const std::int64_t c : b.children)
      grandchildren =
          grandchildren || (c >= 0 && blocks[static_cast<std::size_t>(c)].children[0] >= 0);
    node.push_back(leaf ? 1 : grandchildren ? 3 : 2);
    for (int d = 0; d < 3; ++d) {
      bbox.insert(bbox.end(), {b.lo[d], b.hi[d]});
      size.push_back(b.hi[d] - b.lo[d]);
      centre.push_back(0.5 * (b.lo[d] + b.hi[d]));
    }
    // Face neighbours are not needed by amrvr's reader; -1 leaves them unknown.
    gid.insert(gid.end(), 6, -1);
    gid.push_back(b.parent < 0 ? -1 : b.parent + 1);
    for (const std::int64_t c : b.children)
      gid.push_back(c < 0 ? -1 : c + 1);
  }
  const amr::IntVect& n = t.block_cells;
  hdf5::Writer w(path);
  w.ints("file format version", {9}, {1});
  w.name_values("integer scalars",
                {{"nxb", n[0]},
                 {"nyb", n[1]},
                 {"nzb", n[2]},
                 {"dimensionality", 3},
                 {"globalnumblocks", static_cast<double>(nb)}},
                true);
  w.name_values("real scalars", {{"time", t.time}}, false);
  w.name_values("integer runtime parameters",
                {{"lrefine_min", 1},
                 {"lrefine_max", t.max_level + 1},
                 {"nblockx", t.root_blocks[0]},
                 {"nblocky", t.root_blocks[1]},
                 {"nblockz", t.root_blocks[2]}},
                true);
  w.name_values("real runtime parameters",
                {{"xmin", t.lo[0]},
                 {"xmax", t.hi[0]},
                 {"ymin", t.lo[1]},
                 {"ymax", t.hi[1]},
                 {"zmin", t.lo[2]},
                 {"zmax", t.hi[2]}},
                false);
  w.name_strings("string runtime parameters", {{"geometry", "cartesian"}});
  w.strings("unknown names", t.variables, {static_cast<std::int64_t>(t.variables.size()), 1});
  w.ints("refine level", level, {nb});
  w.ints("node type", node, {nb});
  w.ints("gid", gid, {nb, 15});
  w.reals("bounding box", bbox, false, {nb, 3, 2});
  w.reals("block size", size, false, {nb, 3});
  w.reals("coordinates", centre, false, {nb, 3});
  std::vector<double> v;
  for (std::size_t var = 0; var < t.variables.size(); ++var) {
    v.clear();
    v.reserve(static_cast<std::size_t>(nb) * n[0] * n[1] * n[2]);
    for (const Block& b : blocks) {
      const amr::Vec3d dx = (b.hi - b.lo) / amr::Vec3d(n[0], n[1], n[2]);
      for (int z = 0; z < n[2]; ++z)
        for (int y = 0; y < n[1]; ++y)
          for (int x = 0; x < n[0]; ++x)
            v.push_back(
                t.value(static_cast<int>(var), b.lo + dx * amr::Vec3d(x + 0.5, y + 0.5, z + 0.5)));
    }
    w.reals(t.variables[var], v, as_float32, {nb, n[2], n[1], n[0]});
  }
}

} // namespace amrvr::io

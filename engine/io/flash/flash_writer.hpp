#pragma once
// FLASH files written, in the layout flash_reader.hpp describes, for `amrvr bench io` and
// round-trip tests: an octree of equal blocks refined by 2 wherever a predicate asks, parents
// stored with their data, blocks in PARAMESH's depth-first order.
#include "amr/box.hpp"
#include "amr/hierarchy.hpp"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace amrvr::io {

struct FlashOctree {
  amr::IntVect root_blocks{1, 1, 1};
  amr::IntVect block_cells{8, 8, 8}; // nxb, nyb, nzb (even)
  amr::Vec3d lo{0, 0, 0}, hi{1, 1, 1};
  int max_level = 0; // refine levels 1 .. max_level + 1
  // Whether the block of `level` (0 = root) spanning [lo, hi] gets 8 children.
  std::function<bool(int level, const amr::Vec3d& lo, const amr::Vec3d& hi)> refine;
  // Variables and their values at a cell centre.
  std::vector<std::string> variables{"dens"};
  std::function<double(int variable, const amr::Vec3d& x)> value;
  double time = 0.0;
};

// DataError naming the file when it cannot be written.
void write_flash(const FlashOctree& tree, const std::filesystem::path& path, bool as_float32);

} // namespace amrvr::io

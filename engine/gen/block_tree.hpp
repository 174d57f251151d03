#pragma once
// A leaf-only hierarchy of equal blocks (amr::HierarchyKind::LeafOnly), as Athena++ and
// PARAMESH refine: a lattice of root blocks, each block whose centre lies within a level's radius
// of the domain centre replaced by its eight children, down the levels. For benchmarks of the
// leaf-only readers (`bench io`) and tests; the cell data is one field, `density`, smooth in
// space.
#include "amr/hierarchy.hpp"

#include <vector>

namespace amrvr::gen {

struct BlockTreeOptions {
  amr::IntVect root_blocks{16, 16, 16};
  int block_cells = 8; // cells per block edge
  // Refinement radii (fractions of the unit domain) of levels 0, 1, …: a block of level l whose
  // centre lies within radius[l] of the centre is refined. Their count is the number of levels
  // below the root.
  std::vector<double> radius{0.4, 0.24};
};

[[nodiscard]] amr::Hierarchy make_block_tree(const BlockTreeOptions& options = {});

} // namespace amrvr::gen

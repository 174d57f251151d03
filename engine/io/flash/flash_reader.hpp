#pragma once
// FLASH's PARAMESH plotfiles and checkpoints (HDF5, file format version 8 and later, as FLASH's
// io_writeData writes them and yt's flash frontend reads them). Reading loads the structure only;
// cell data is read per block and variable on demand through the GridSource attached to the
// returned hierarchy.
//
// The layout:
//   unknown names     [nvar][1] fixed-length strings: the variables, each a dataset of its own
//   <variable>        [nb][nzb][nyb][nxb] floats (x fastest): every block the same size
//   refine level      [nb] integers from 1 (the root blocks)
//   node type         [nb] 1 for a leaf, 2 or 3 for a block with children
//   bounding box      [nb][3][2] lower and upper corner per axis
//   block size        [nb][3], coordinates [nb][3] (block centres)
//   gid               [nb][15] 1-based block numbers, -1 for none: 6 face neighbours, the
//                     parent, 8 children (x fastest, then y, then z)
//   integer scalars, real scalars, integer runtime parameters, real runtime parameters
//                     {name, value} tables: nxb, nyb, nzb, dimensionality, time (runtime
//                     parameters win over scalars of the same name, as in yt)
//   string runtime parameters   geometry (only cartesian is read)
// Refinement is by 2 and parent blocks hold data too: refine level N is the hierarchy's level
// N-1, a nested Berger–Colella hierarchy. Each block's index box comes from its bounding box
// rounded to its level's block lattice, after which only integers decide anything.
#include "amr/hierarchy.hpp"

#include <filesystem>

namespace amrvr::io {

// An HDF5 file with the datasets `unknown names` and `refine level`.
[[nodiscard]] bool is_flash_file(const std::filesystem::path& path);

// Throws DataError "<file>: <object>: expected …, got …"; refuses 1D and 2D files, curvilinear
// geometry and files without parent blocks (leaf-only: not read yet); validates the hierarchy
// (amr::validate) before returning.
[[nodiscard]] amr::Hierarchy read_flash(const std::filesystem::path& path);

} // namespace amrvr::io

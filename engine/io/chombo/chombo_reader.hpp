#pragma once
// Chombo's AMR HDF5 files (Chombo's WriteAMRHierarchyHDF5, and the codes that write its format:
// PLUTO, Orion2). Reading loads the structure only; cell data is read per grid and component on
// demand through the GridSource attached to the returned hierarchy.
//
// The layout, as Chombo writes it and yt's chombo frontend reads it:
//   /                 attributes num_levels, num_components, component_N (names), time (or
//                     level_0's time)
//   /Chombo_global    attribute SpaceDim (3 here; 1D and 2D files are refused)
//   /level_N          attributes dx (cell size), ref_ratio (to level N+1), prob_domain (a box);
//                     datasets boxes (compound {lo_i..hi_k}, inclusive), data:datatype=0 (one flat
//                     float array), data:offsets=0 (where each box's data starts, nboxes + 1
//                     entries; computed from the boxes when absent)
//   /level_N/data_attributes  attribute outputGhost (ghost cells around every box; 0 if absent)
// Per box the components follow one another, each in Fortran order (x fastest) over the box grown
// by the ghost cells. The world origin is 0: the domain spans dx_0 · prob_domain.
#include "amr/hierarchy.hpp"

#include <filesystem>

namespace amrvr::io {

// An HDF5 file with a Chombo_global group.
[[nodiscard]] bool is_chombo_file(const std::filesystem::path& path);

// Throws DataError "<file>: <object>: expected …, got …"; validates the hierarchy
// (amr::validate) before returning.
[[nodiscard]] amr::Hierarchy read_chombo(const std::filesystem::path& path);

} // namespace amrvr::io

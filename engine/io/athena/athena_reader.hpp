#pragma once
// Athena++ HDF5 outputs (`.athdf`, written by Athena++'s athena_hdf5.cpp and read by yt's
// athena_pp frontend). Reading loads the structure only; cell data is read per block and variable
// on demand through the GridSource attached to the returned hierarchy.
//
// The layout:
//   /    attributes NumMeshBlocks, MeshBlockSize (nx1, nx2, nx3 cells of every block),
//        RootGridSize (cells of level 0), RootGridX1/X2/X3 (min, max, ratio), MaxLevel (levels
//        below the root, 0 without refinement), Time, Coordinates ("cartesian", …),
//        DatasetNames (one per data array), NumVariables (variables of each), VariableNames (all
//        variables, in the order of DatasetNames)
//        datasets Levels [nb] (level of each block, 0 = root), LogicalLocations [nb][3] (the
//        block's position at its level, in blocks), x1f/x2f/x3f [nb][nx+1] (face coordinates),
//        and one array per DatasetNames entry (`prim`, `cons`, `uov`, …),
//        [nvar][nb][nx3][nx2][nx1], float32 or float64, x fastest.
// Only the leaves of Athena++'s octree are stored, so the hierarchy is leaf-only
// (amr::HierarchyKind::LeafOnly): level L's index space is RootGridSize · 2^L and block b covers
// LogicalLocations[b] · MeshBlockSize .. + MeshBlockSize − 1 of its level.
//
// Refused, each with the object and what was expected: non-uniform spacing (a RootGridX ratio other
// than 1), coordinates other than cartesian, 1D and 2D files (a size of 1 along x2 or x3), faces
// in x1f/x2f/x3f that disagree with the block's location, and leaves that overlap.
#include "amr/hierarchy.hpp"

#include <filesystem>

namespace amrvr::io {

// A path ending in `.athdf` (as yt decides).
[[nodiscard]] bool is_athena_path(const std::filesystem::path& path);

// Throws DataError "<file>: <object>: expected …, got …"; validates the hierarchy
// (amr::validate) before returning.
[[nodiscard]] amr::Hierarchy read_athena(const std::filesystem::path& path);

} // namespace amrvr::io

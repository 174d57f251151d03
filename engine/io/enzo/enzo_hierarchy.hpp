#pragma once
// Enzo's text metadata (Enzo 2.x, as its WriteDataHierarchy and WriteParameterFile write it, and
// yt's enzo frontend reads it), parsed from text so that the fuzzer can feed it bytes:
//
// The parameter file (`DD0010/data0010`): `Key = value ...` lines, `#` comments. Read here:
// TopGridRank (3), TopGridDimensions, DomainLeftEdge, DomainRightEdge, RefineBy, InitialTime and
// the field names DataLabel[0..n-1]; every other key is ignored.
//
// The hierarchy (`data0010.hierarchy`), one block per grid, numbered from 1 in file order:
//   Grid = 1
//   GridRank = 3
//   GridDimension = 22 22 22        cells including the ghost zones
//   GridStartIndex = 3 3 3          the active cells, inclusive, within GridDimension
//   GridEndIndex = 18 18 18
//   GridLeftEdge = 0 0 0            the active cells' corners, world units
//   GridRightEdge = 1 1 1
//   Time = 0.5
//   NumberOfBaryonFields = 2
//   BaryonFileName = ./DD0010/data0010.cpu0000
//   Pointer: Grid[1]->NextGridThisLevel = 0
//   Pointer: Grid[1]->NextGridNextLevel = 2
// The pointers form Enzo's grid tree: NextGridNextLevel is a grid's first child (one level finer),
// NextGridThisLevel the next grid with the same parent (the next top grid for level 0); 0 is
// none. Grid 1 is the first top grid. Enzo writes a grid's pointer lines after the blocks of the
// grids they lead to, so a pointer may name any grid of the file.
#include "amr/box.hpp"
#include "amr/hierarchy.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace amrvr::io {

// Limits beyond which a file is treated as corrupt rather than allocated for.
inline constexpr int kEnzoMaxLevels = 64;
inline constexpr int kEnzoMaxFields = 4096;
inline constexpr std::int64_t kEnzoMaxGrids = 50'000'000;
inline constexpr std::int64_t kEnzoMaxCells = std::int64_t{1} << 30; // per axis, finest level

struct EnzoParameters {
  std::array<std::int64_t, 3> top_grid_dimensions{};
  amr::Vec3d domain_left{0, 0, 0};
  amr::Vec3d domain_right{1, 1, 1};
  int refine_by = 2;
  double time = 0.0;
  std::vector<std::string> fields; // DataLabel[0..n-1]
};

struct EnzoGrid {
  int id = 0;                                // from 1
  int line = 0;                              // of its "Grid = N" line, for messages
  std::array<std::int64_t, 3> dimension{};   // GridDimension, with ghost zones
  std::array<std::int64_t, 3> start_index{}; // GridStartIndex
  std::array<std::int64_t, 3> end_index{};   // GridEndIndex, inclusive
  amr::Vec3d left_edge{0, 0, 0};
  amr::Vec3d right_edge{0, 0, 0};
  double time = 0.0;
  int num_baryon_fields = 0;
  std::string baryon_file; // as written; empty when the grid has no baryon fields
  int next_this_level = 0; // pointers, 0: none
  int next_next_level = 0;
  // From the pointer tree:
  int level = 0;
  int parent = 0; // 0: a top grid

  // GridEndIndex - GridStartIndex + 1 per axis.
  [[nodiscard]] std::array<std::int64_t, 3> active_cells() const;
};

// Throws DataError "<file>: <object> (line N): expected …, got …".
[[nodiscard]] EnzoParameters parse_enzo_parameters(std::string_view text, const std::string& file);
// Grids in file order (grids[i].id == i + 1), with level and parent from the pointer tree; a
// pointer to a missing grid, a grid reached twice (a cycle) or never, a rank other than 3, a
// missing key or an index range outside GridDimension fail naming the grid.
[[nodiscard]] std::vector<EnzoGrid> parse_enzo_hierarchy(std::string_view text,
                                                         const std::string& file);

// Each grid's index box in its level's index space: (edge - DomainLeftEdge) / (level cell size)
// must be an integer (within 1e-6 of a cell) and the box as wide as the grid's active cells.
// Level l's domain is TopGridDimensions · RefineBy^l cells.
[[nodiscard]] amr::Box enzo_level_domain(const EnzoParameters& p, int level);
[[nodiscard]] amr::Box enzo_grid_box(const EnzoParameters& p, const EnzoGrid& g,
                                     const std::string& file);

} // namespace amrvr::io

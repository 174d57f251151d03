#pragma once
// AMReX / BoxLib plotfiles (HyperCLaw-V1.1): the directory with Header, Level_N/Cell_H and
// Level_N/Cell_D_* FAB files. Reading loads the structure only; cell data is read per grid on
// demand through the GridSource attached to the returned hierarchy.
#include "amr/hierarchy.hpp"

#include <filesystem>

namespace amrvr::io {

enum class RealType { Float32, Float64 };
enum class ByteOrder { Little, Big };

// Structure of the plotfile in `dir` (Header, every Cell_H, FAB headers are not read). Validates
// the hierarchy (amr::validate) before returning; throws DataError naming file, line/field and
// what is wrong.
[[nodiscard]] amr::Hierarchy read_plotfile(const std::filesystem::path& dir);

struct PlotfileWriteOptions {
  int cell_h_version = 1; // 1 (per-FAB headers + min/max tables) or 3
  RealType real_type = RealType::Float64;
  ByteOrder byte_order = ByteOrder::Little;
  int grids_per_data_file = 64; // FABs per Cell_D_NNNNN file
};

// Writes every level and grid of `h`, reading cell data through h.source(), as AMReX would.
void write_plotfile(const amr::Hierarchy& h, const std::filesystem::path& dir,
                    const PlotfileWriteOptions& options = {});

} // namespace amrvr::io

namespace amrvr::io {

// What AMReX codes that keep ghost cells in their plotfiles write; for tests of the reader.
struct PlotfileGhostOptions {
  amr::IntVect ngrow{0, 0, 0};
  bool ngrow_as_vector = false; // "(1,1,1)" rather than "1" in Cell_H
  double ghost_value = 0.0;     // stored in every ghost cell
};
void write_plotfile(const amr::Hierarchy& h, const std::filesystem::path& dir,
                    const PlotfileWriteOptions& options, const PlotfileGhostOptions& ghosts);

} // namespace amrvr::io

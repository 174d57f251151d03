#pragma once
// A level's MultiFab header `Level_N/Cell_H` (AMReX VisMF::Header): version, how, ncomp, ngrow
// (an int or an IntVect), the BoxArray `(N 0 ... )`, N `FabOnDisk: file offset` lines, and for
// versions 1 and 3 per-FAB min and max tables; versions 2-4 end with a RealDescriptor because
// their FABs carry no header.
#include "amr/box.hpp"
#include "io/fab.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace amrvr::io {

struct CellHeader {
  struct FabOnDisk {
    std::string file; // "Cell_D_00000", relative to the Cell_H's folder
    std::uint64_t offset = 0;
  };
  int version = 1;
  int how = 0;
  int ncomp = 0;
  amr::IntVect ngrow{0, 0, 0};
  bool ngrow_as_vector = false; // how ngrow is written
  std::vector<amr::Box> boxes;  // valid regions
  std::vector<FabOnDisk> fabs;
  std::vector<std::vector<double>> min, max; // [box][comp]; empty when the version has none
  std::optional<RealFormat> real_format;     // versions 2-4 only
};

[[nodiscard]] CellHeader parse_cell_header(std::string_view text, const std::string& file);
[[nodiscard]] std::string format_cell_header(const CellHeader& h);

} // namespace amrvr::io

#pragma once
// The plotfile's top-level `Header` (HyperCLaw-V1.1, as AMReX's WriteGenericPlotfileHeader
// writes it; CartGrid-V2.0 is accepted too). Parsing takes the text and a file name for messages
// so the fuzzer can feed it bytes.
#include "amr/box.hpp"
#include "amr/hierarchy.hpp"

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace amrvr::io {

// Limits beyond which a Header is treated as corrupt rather than allocated for.
inline constexpr int kMaxFields = 100000;
inline constexpr int kMaxLevels = 64;
inline constexpr int kMaxRatio = 16;
inline constexpr std::int64_t kMaxGridsPerLevel = 50'000'000;

struct PlotfileHeader {
  struct LevelEntry {
    int level = 0;
    double time = 0.0;
    int step = 0;
    std::vector<std::pair<amr::Vec3d, amr::Vec3d>> grid_bounds; // physical lo, hi per grid
    std::string cell_path;                                      // "Level_0/Cell"
    int line = 0;                                               // of the "lev ngrids time" line
  };
  std::string version = "HyperCLaw-V1.1";
  std::vector<std::string> fields;
  double time = 0.0;
  amr::Vec3d prob_lo{0, 0, 0};
  amr::Vec3d prob_hi{1, 1, 1};
  std::vector<int> ratios;       // finest_level entries
  std::vector<amr::Box> domains; // one per level
  std::vector<int> steps;        // one per level
  std::vector<amr::Vec3d> dx;    // one per level
  int coord_sys = 0;
  std::vector<LevelEntry> levels;
};

[[nodiscard]] PlotfileHeader parse_plotfile_header(std::string_view text, const std::string& file);
[[nodiscard]] std::string format_plotfile_header(const PlotfileHeader& h);

// Shortest text that reads back as exactly `v`.
[[nodiscard]] std::string format_real(double v);

} // namespace amrvr::io

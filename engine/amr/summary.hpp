#pragma once
// What `amrvr info` reports about a hierarchy. The structure part never reads cell data; a scan
// reads every grid once.
//
// JSON (`amrvr info --json`), format_version 1. Keys are stable; new keys may be added, none
// removed or changed in meaning without bumping format_version.
//   {
//     "format_version": 1,
//     "name": "plt00100",                 data set name (directory path or preset)
//     "time": 0.0,                        simulation time
//     "kind": "nested",                   or "leaf-only" (amr::HierarchyKind)
//     "prob_lo": [x, y, z], "prob_hi": [x, y, z],   physical domain corners
//     "num_levels": 3, "num_grids": 412, "num_cells": 5123456,
//     "num_cells_covered": 812345,        cells of all levels covered by a finer level
//     "data_bytes": 81975296,             num_cells x fields x 8: all data as float64 in memory
//     "levels": [ {
//         "level": 0,
//         "domain": {"lo": [0,0,0], "hi": [31,31,79]},   inclusive cell indices
//         "ratio_to_next": 2,             0 on the finest level
//         "cell_size": [dx, dy, dz],
//         "num_grids": 12, "num_cells": 81920,
//         "num_cells_covered": 4096       cells covered by the next finer level's grids
//     }, ... ],
//     "fields": [ {
//         "name": "density",
//         "min": 0.1, "max": 2.5,         from the Cell_H min/max tables (or a generator);
//                                         null when some grid has no recorded range
//         "scan": {                       only with --scan ("scanned": true):
//           "min": 0.1, "max": 2.5,       exact, over finite values; null if none is finite
//           "nan_count": 0, "inf_count": 0
//         }
//     }, ... ],
//     "scanned": false
//   }
#include "amr/hierarchy.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace amrvr::amr {

struct LevelSummary {
  int level = 0;
  Box domain;
  int ratio_to_next = 0;
  Vec3d cell_size{};
  std::int64_t num_grids = 0;
  std::int64_t num_cells = 0;
  std::int64_t num_cells_covered = 0; // covered by the next finer level
};

struct FieldScan {
  std::optional<FieldRange> range; // finite values only
  std::int64_t nan_count = 0;
  std::int64_t inf_count = 0;
};

struct FieldSummary {
  std::string name;
  std::optional<FieldRange> range; // from per-grid ranges; absent if any grid lacks one
  std::optional<FieldScan> scan;
};

struct Summary {
  std::string name;
  double time = 0.0;
  HierarchyKind kind = HierarchyKind::Nested;
  Vec3d prob_lo{}, prob_hi{};
  std::vector<LevelSummary> levels;
  std::vector<FieldSummary> fields;
  std::int64_t num_grids = 0;
  std::int64_t num_cells = 0;
  std::int64_t num_cells_covered = 0;
  std::int64_t data_bytes = 0;
  bool scanned = false;
};

// Cells of each level covered by the next finer level's grids, computed exactly on the integer
// boxes (0 for the finest level).
[[nodiscard]] std::vector<std::int64_t> covered_cells_per_level(const Hierarchy& h);

// With `scan`, reads every grid and component through h.source().
[[nodiscard]] Summary summarize(const Hierarchy& h, bool scan = false);
[[nodiscard]] nlohmann::json to_json(const Summary& s);
[[nodiscard]] std::string to_text(const Summary& s);

} // namespace amrvr::amr

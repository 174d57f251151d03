#pragma once
// A Berger–Colella AMR hierarchy: levels of non-overlapping Cartesian grids, each level refining
// the previous one by an integer ratio. Holds the structure only; cell data is read on demand
// through a GridSource and cached (with accounting) by a GridCache.
//
// Two kinds (HierarchyKind): nested, where every fine grid lies over coarser grids that hold the
// averaged-down data (AMReX, Chombo), and leaf-only, where a level has holes under the finer levels
// and only the leaves hold data (Athena++, FLASH files without parents).
#include "amr/box.hpp"

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace amrvr::amr {

// World coordinates (prob_lo/prob_hi units). GLM's vector: its operators and glm::dot, cross,
// length and normalize are found by argument lookup. Beware: the member v.length() is GLSL's
// component count (3); the Euclidean length is glm::length(v).
using Vec3d = glm::dvec3;

struct FieldRange {
  double min = 0.0;
  double max = 0.0;
};

struct Grid {
  Box box;                        // in its level's index space, inclusive
  std::vector<FieldRange> ranges; // per component; empty when the file has no min/max table
};

struct Level {
  Box domain;            // the level's whole index domain
  int ratio_to_next = 0; // refinement ratio to the next finer level; 0 on the finest
  std::vector<Grid> grids;
  [[nodiscard]] std::int64_t num_cells() const;
  // The grids' boxes, in grid order (what a BoxIndex of the level is built from).
  [[nodiscard]] std::vector<Box> boxes() const;
};

// Identifies one grid of a hierarchy.
struct GridRef {
  int level = 0;
  int index = 0;
  friend bool operator==(const GridRef&, const GridRef&) = default;
};

class GridSource;

enum class HierarchyKind {
  // Level 0 covers the domain and each level nests in the previous one (amr::validate checks it).
  Nested,
  // The levels together cover the domain, the finest wins where they overlap; a coarse level has
  // no data under a finer one, so a frame must draw every level (no max level, no level of detail).
  LeafOnly,
};
[[nodiscard]] const char* to_string(HierarchyKind k); // "nested", "leaf-only"

class Hierarchy {
public:
  std::string name;                // file or preset name, for messages
  std::vector<std::string> fields; // component names
  double time = 0.0;
  HierarchyKind kind = HierarchyKind::Nested;
  Vec3d prob_lo{0, 0, 0};
  Vec3d prob_hi{1, 1, 1};
  std::vector<Level> levels;

  [[nodiscard]] int num_levels() const { return static_cast<int>(levels.size()); }
  [[nodiscard]] int finest_level() const { return num_levels() - 1; }
  [[nodiscard]] const Grid& grid(GridRef g) const { return levels.at(g.level).grids.at(g.index); }
  [[nodiscard]] std::int64_t num_grids() const;
  [[nodiscard]] std::int64_t num_cells() const;

  // Index of a component by name; throws DataError listing the available names.
  [[nodiscard]] int field_index(const std::string& field) const;

  // Product of refinement ratios from level `from` up to (finer) level `to` (1 when equal).
  [[nodiscard]] int ratio_between(int from, int to) const;
  // Cell size of a level in world units, derived from the integer domain and prob_lo/hi.
  [[nodiscard]] Vec3d cell_size(int level) const;
  // World-space corners of an index box of a level.
  [[nodiscard]] std::pair<Vec3d, Vec3d> world_bounds(int level, const Box& box) const;

  // Cell data on demand (the structure never needs it).
  void set_source(std::shared_ptr<const GridSource> source) { source_ = std::move(source); }
  [[nodiscard]] const std::shared_ptr<const GridSource>& source() const { return source_; }

private:
  std::shared_ptr<const GridSource> source_;
};

// Whether two hierarchies have the same structure (domain, fields, levels, ratios and grid boxes,
// in order): a time series' steps that agree on it share a kd-tree and keep their GPU grids
// (issue 18); only cell data may differ.
[[nodiscard]] bool same_structure(const Hierarchy& a, const Hierarchy& b);

// Where cell data comes from: a plotfile on disk or data generated in memory.
class GridSource {
public:
  virtual ~GridSource() = default;
  // Values of one component of one grid, x fastest, box.num_cells() entries. Throws DataError on
  // bad or short data.
  [[nodiscard]] virtual std::vector<double> read(GridRef grid, int component) const = 0;
};

} // namespace amrvr::amr

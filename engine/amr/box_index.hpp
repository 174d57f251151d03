#pragma once
// A uniform-bin spatial index over boxes of one index space: which boxes may intersect a query
// box. Used for overlap and nesting checks on levels with tens of thousands of grids.
#include "amr/box.hpp"

#include <cstdint>
#include <vector>

namespace amrvr::amr {

class BoxIndex {
public:
  explicit BoxIndex(const std::vector<Box>& boxes);
  // Indices of boxes that intersect `query`, each once, ascending.
  [[nodiscard]] std::vector<int> intersecting(const Box& query) const;
  // Cells of `query` covered by the (assumed non-overlapping) indexed boxes.
  [[nodiscard]] std::int64_t covered_cells(const Box& query) const;

private:
  [[nodiscard]] Box bin_range(const Box& b) const;
  std::vector<Box> boxes_;
  IntVect origin_{0, 0, 0};
  IntVect bin_size_{1, 1, 1};
  IntVect bins_{1, 1, 1};
  std::vector<std::vector<int>> bin_members_;
};

} // namespace amrvr::amr

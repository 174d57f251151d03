#pragma once
// Berger–Rigoutsos point clustering (Berger & Rigoutsos 1991, "An algorithm for point clustering
// and grid generation"), as AMR codes use it to turn flagged cells into grid boxes: a box whose
// flagged fraction is below the efficiency threshold is cut at a hole of its signatures, else at
// the strongest inflection point of the signatures' Laplacian, else in half, and the two halves
// are clustered again.
#include "amr/box.hpp"

#include <cstddef>
#include <vector>

namespace amrvr::gen {

struct ClusterOptions {
  double efficiency = 0.7; // accept a box once flagged cells / box cells reaches this
  int min_width = 1;       // no cut leaves a side narrower than this many cells
};

struct Cluster {
  amr::Box box; // bounding box of points[begin, end)
  std::size_t begin = 0;
  std::size_t end = 0;
};

// Clusters distinct points; reorders `points` so that each cluster owns a contiguous range.
// The boxes are disjoint and cover every point; each has efficiency >= options.efficiency or
// cannot be cut (every side shorter than 2 * min_width).
[[nodiscard]] std::vector<Cluster> cluster_points(std::vector<amr::IntVect>& points,
                                                  const ClusterOptions& options);

// The boxes of cluster_points only.
[[nodiscard]] std::vector<amr::Box> berger_rigoutsos(std::vector<amr::IntVect> points,
                                                     const ClusterOptions& options);

} // namespace amrvr::gen

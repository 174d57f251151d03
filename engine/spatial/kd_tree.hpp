#pragma once
// The homogenizing kd-tree of §3.1: splits an AMR hierarchy into non-overlapping grid patches
// (each a box of exactly one grid) that tile the domain at the finest resolution present.
// All boxes here are in the integer index space of the hierarchy's finest level (`fine` boxes),
// so no floating-point tolerance ever decides topology.
#include "amr/hierarchy.hpp"

#include <vector>

namespace amrvr::spatial {

struct Patch {
  amr::GridRef grid;   // the one grid whose data this patch shows
  amr::Box box;        // the patch in its grid's level index space (inside grid.box)
  amr::Box fine_box;   // the same region in finest-level index space
  double cost = 0.0;   // estimated rendering cost (§3.3)
};

struct KdNode {
  amr::Box fine_box;   // region of this node, finest-level index space
  int axis = -1;       // split axis for interior nodes, -1 for leaves
  int split = 0;       // interior: cells with index < split (finest space, on axis) go left
  int left = -1, right = -1;
  int patch = -1;      // leaf: index into patches()
  double cost = 0.0;   // leaf: patch cost; interior: sum of children
};

class KdTree {
public:
  // max_level < 0 means all levels; otherwise levels above max_level are ignored (§5).
  static KdTree build(const amr::Hierarchy& h, int max_level = -1);

  [[nodiscard]] const std::vector<Patch>& patches() const { return patches_; }
  [[nodiscard]] const std::vector<KdNode>& nodes() const { return nodes_; }
  [[nodiscard]] int root() const { return root_; }
  [[nodiscard]] int depth() const;
  [[nodiscard]] int max_level() const { return max_level_; }

  // Patch indices in back-to-front order for a perspective eye (world coordinates; may be inside
  // the domain, on a split plane or on a patch corner).
  [[nodiscard]] std::vector<int> back_to_front(const amr::Vec3d& eye_world) const;
  // Patch indices back to front for an orthographic view looking along `view_dir` (world).
  [[nodiscard]] std::vector<int> back_to_front_ortho(const amr::Vec3d& view_dir) const;

  // Implementation detail shared with the builder.
  std::vector<Patch> patches_;
  std::vector<KdNode> nodes_;
  int root_ = -1;
  int max_level_ = 0;
  const amr::Hierarchy* hierarchy_ = nullptr;
};

} // namespace amrvr::spatial

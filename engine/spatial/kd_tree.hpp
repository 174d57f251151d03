#pragma once
// The homogenizing kd-tree of §3.1: splits an AMR hierarchy into non-overlapping grid patches
// (each a box of exactly one grid) that tile the domain at the finest resolution present.
// All boxes here are in the integer index space of the tree's finest level, max_level() (`fine`
// boxes), so no floating-point tolerance ever decides topology. World coordinates of a fine box:
// h.world_bounds(tree.max_level(), box).
//
// Construction (§3.1): the tree starts as one empty leaf for the whole domain; the levels are
// inserted in order of increasing resolution. An interior node wholly inside a grid of the level
// being inserted becomes a leaf of that grid (its subtree is dropped); a leaf partially covered
// is split until its pieces are either covered by one grid or by none. The grids of one level are
// inserted together, which the paper allows (their order is free): each split plane is chosen
// among the faces of that level's grids to balance the estimated final cost (including the finer
// levels nested inside) while cutting as little grid cost as possible, so the tree stays balanced
// for the domain-block decomposition of §3.3.2.
//
// Regions no level-0 grid covers become leaves with patch == -1 (no data there; renderers treat
// them as empty). AMReX level 0 always covers the domain, so plotfiles never have them. In a
// leaf-only hierarchy (amr::HierarchyKind::LeafOnly) the holes of a level are filled by the finer
// levels inserted after it, the same way a finer grid replaces a coarser leaf; such a tree must
// hold every level and every grid (a coarser level has no data under the finer ones), so build()
// refuses a lower max_level or a mask that leaves a grid out.
#include "amr/hierarchy.hpp"

#include <vector>

namespace amrvr::spatial {

struct Patch {
  amr::GridRef grid; // the one grid whose data this patch shows
  amr::Box box;      // the patch in its grid's level index space (inside grid.box)
  amr::Box fine_box; // the same region in finest-level index space
  double cost = 0.0; // estimated rendering cost (§3.3, see cost.hpp)
};

struct KdNode {
  amr::Box fine_box; // region of this node, finest-level index space
  int axis = -1;     // split axis for interior nodes, -1 for leaves
  int split = 0;     // interior: cells with index < split (finest space, on axis) go left
  int left = -1, right = -1;
  int patch = -1;    // leaf: index into patches(); -1 for a leaf no grid covers
  double cost = 0.0; // leaf: patch cost; interior: sum of children
};

// Where the viewer is: a point (perspective) or a direction (orthographic: at infinity, looking
// along `dir`, which points from the viewer into the scene).
struct Viewpoint {
  amr::Vec3d v{0, 0, 0};
  bool orthographic = false;
  static Viewpoint eye(const amr::Vec3d& eye_world) { return {eye_world, false}; }
  static Viewpoint direction(const amr::Vec3d& view_dir) { return {view_dir, true}; }
};

struct KdTreeStats {
  int depth = 0; // longest root-to-leaf path (edges)
  int leaves = 0;
  int patches = 0;
  int empty_leaves = 0; // leaves with patch == -1
  double mean_leaf_depth = 0.0;
  double log2_leaves = 0.0; // depth of a perfectly balanced tree with this many leaves
  // Mean over interior nodes of heavier child cost / node cost (0.5: perfectly balanced, 1: all
  // cost on one side); `top_balance` averages only over nodes of depth < 4 (what domain-block
  // decomposition into up to 16 subtrees sees).
  double balance = 0.0;
  double top_balance = 0.0;
  double build_seconds = 0.0;
};

struct KdTreeOptions {
  // After homogenization, leaves costing more than this fraction of the total are halved (still
  // patches of the same grid, never below 64 cells) so that cost-range decomposition can balance
  // within a patch's cost: with §3.1's leaves alone a coarse patch can cost a large part of what
  // one of 16 nodes should get. 0 keeps exactly the leaves of §3.1.
  double max_patch_cost_fraction = 1.0 / 1024.0;
  // Split planes minimize  s × (heavier side's estimated cost / node cost + cut_penalty × grids
  // cut / all grids) + (1 − s) × (balance / 4 + grids cut / grids in the node), where
  // s = min(1, 16 × node cost / total cost): near the root, balance and replication (grids two
  // domain-block nodes load) decide; deeper down, not cutting grids (fewer patches) wins.
  double cut_penalty = 4.0;
};

class KdTree {
public:
  // max_level < 0 means all levels; otherwise levels above max_level are ignored (§5); a
  // max_level above the finest level means all levels. Throws DataError on hierarchies it cannot
  // homogenize (overlapping grids of one level, fine grids not aligned to the cells they refine,
  // inconsistent level domains); run amr::validate first for a complete list of problems.
  static KdTree build(const amr::Hierarchy& h, int max_level = -1);
  static KdTree build(const amr::Hierarchy& h, int max_level, const KdTreeOptions& options);
  // Only the grids with keep[level][index] != 0 (levels or indices beyond `keep` are kept): the
  // screen-space level of detail (render/level_of_detail.hpp). Keep every level-0 grid, and a
  // grid only with the coarser grids under it, or the tree has holes.
  using GridMask = std::vector<std::vector<char>>;
  static KdTree build(const amr::Hierarchy& h, int max_level, const KdTreeOptions& options,
                      const GridMask& keep);

  [[nodiscard]] const std::vector<Patch>& patches() const { return patches_; }
  // In left-first pre-order: the root is node 0, a parent precedes its children and a left
  // subtree precedes the right one.
  [[nodiscard]] const std::vector<KdNode>& nodes() const { return nodes_; }
  [[nodiscard]] int root() const { return root_; }
  [[nodiscard]] int depth() const { return depth_; }
  [[nodiscard]] int max_level() const { return max_level_; }
  [[nodiscard]] const KdTreeStats& stats() const { return stats_; }
  // World coordinate (on the node's axis) of an interior node's split plane, computed from the
  // integer split exactly as amr::Hierarchy::world_bounds computes the finest level's bounds.
  [[nodiscard]] double split_world(int node) const {
    return split_world_.at(static_cast<std::size_t>(node));
  }
  // For interior `node`: true when its right child lies behind (is visited first). A viewpoint
  // exactly on the plane, or a view direction parallel to it, may take either order; this
  // returns false then.
  [[nodiscard]] bool right_first(int node, const Viewpoint& view) const;

  // Patch indices in back-to-front order for a perspective eye (world coordinates; may be inside
  // the domain, on a split plane or on a patch corner).
  [[nodiscard]] std::vector<int> back_to_front(const amr::Vec3d& eye_world) const;
  // Patch indices back to front for an orthographic view looking along `view_dir` (world).
  [[nodiscard]] std::vector<int> back_to_front_ortho(const amr::Vec3d& view_dir) const;
  [[nodiscard]] std::vector<int> back_to_front_view(const Viewpoint& view) const;
  // Node indices back to front, not descending below nodes with stop[node] != 0 (which are
  // emitted themselves); every leaf reached is emitted too. stop may be empty (= all leaves).
  [[nodiscard]] std::vector<int> back_to_front_nodes(const Viewpoint& view,
                                                     const std::vector<char>& stop) const;

private:
  friend class KdTreeBuilder;
  std::vector<Patch> patches_;
  std::vector<KdNode> nodes_;
  std::vector<double> split_world_;
  int root_ = -1;
  int max_level_ = 0;
  int depth_ = 0;
  KdTreeStats stats_;
};

} // namespace amrvr::spatial

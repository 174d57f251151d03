#pragma once
// Walks a ray through the homogenizing kd-tree's leaves front to back, and through a patch's
// cells with a 3D DDA. World positions of faces come from ONE formula of the finest-level index
// (fine_to_world), so a kd split plane, the faces of the patches on both sides of it and the cell
// faces inside them are the same doubles, and the ray parameters of consecutive segments are
// shared: the segments tile the ray's part inside the domain with no gap and no overlap.
//
// Ownership is half-open along the ray: a segment is [t0, t1); a point exactly on a face belongs
// to the patch/cell the ray enters there (the one on the far side of the face).
#include "amr/hierarchy.hpp"
#include "render/camera.hpp"
#include "spatial/kd_tree.hpp"

#include <array>
#include <vector>

namespace amrvr::render {

struct PatchSegment {
  int patch = -1;
  double t0 = 0.0, t1 = 0.0; // t0 < t1
};

struct CellSegment {
  amr::IntVect cell{};       // in the patch's level index space
  double t0 = 0.0, t1 = 0.0; // t0 < t1
};

class RayWalker {
public:
  RayWalker(const amr::Hierarchy& h, const spatial::KdTree& tree);

  // The ray's parameter interval inside the domain, [max(t_min, entry), exit); false on a miss.
  [[nodiscard]] bool clip_to_domain(const Ray& ray, double& t0, double& t1) const;

  // Leaves the ray passes, front to back, as segments tiling the clipped interval. `out` is
  // cleared first (pass the same vector again to avoid allocations).
  void patches_along(const Ray& ray, std::vector<PatchSegment>& out) const;

  // The patch's cells along [t0, t1) of the ray, front to back.
  void cells_along(const Ray& ray, int patch, double t0, double t1,
                   std::vector<CellSegment>& out) const;

  // World coordinate of a face of the finest-level index space along `axis`.
  [[nodiscard]] double fine_to_world(int axis, int fine_index) const;
  // World coordinate of the low face of cell `index` (level index space) of a patch.
  [[nodiscard]] double patch_face(int patch, int axis, int index) const;
  // The patch's cell containing world point p, clamped into the patch box.
  [[nodiscard]] amr::IntVect patch_cell_at(int patch, const Vec3& p) const;

  [[nodiscard]] const spatial::KdTree& tree() const { return tree_; }
  [[nodiscard]] const amr::Hierarchy& hierarchy() const { return h_; }

private:
  const amr::Hierarchy& h_;
  const spatial::KdTree& tree_;
  amr::Box root_;                         // finest-level index space
  std::vector<double> split_world_;       // per node
  std::vector<std::array<int, 3>> ratio_; // per patch: fine cells per level cell
  Vec3 dom_lo_{}, dom_hi_{};
};

} // namespace amrvr::render

// Screen-space level of detail (see level_of_detail.hpp).
#include "render/level_of_detail.hpp"

#include <algorithm>
#include <limits>

namespace amrvr::render {

spatial::KdTree::GridMask lod_grids(const amr::Hierarchy& h, const CameraFrame& cam, int height_px,
                                    double lod_pixels, int max_level) {
  const int top = max_level < 0 ? h.finest_level() : std::min(max_level, h.finest_level());
  spatial::KdTree::GridMask keep(h.levels.size());
  const bool ortho = cam.camera().projection == Projection::Orthographic;
  // Pixels per world unit at depth z along forward: height / (2 z half_h), or height / (2 half_h)
  // for an orthographic view (half_h is then the half height in world units).
  const double px_per_unit = static_cast<double>(height_px) / (2.0 * cam.half_h());
  for (int l = 0; l <= top; ++l) {
    const auto& grids = h.levels[static_cast<std::size_t>(l)].grids;
    auto& k = keep[static_cast<std::size_t>(l)];
    k.assign(grids.size(), 0);
    if (l == 0) {
      std::fill(k.begin(), k.end(), 1);
      continue;
    }
    const Vec3 coarse = h.cell_size(l - 1);
    const double cell = std::max({coarse[0], coarse[1], coarse[2]});
    for (std::size_t i = 0; i < grids.size(); ++i) {
      double depth = 1.0;
      if (!ortho) {
        const auto [lo, hi] = h.world_bounds(l, grids[i].box);
        depth = std::numeric_limits<double>::infinity();
        for (int c = 0; c < 8; ++c) {
          const Vec3 p{(c & 1) != 0 ? hi[0] : lo[0], (c & 2) != 0 ? hi[1] : lo[1],
                       (c & 4) != 0 ? hi[2] : lo[2]};
          depth = std::min(depth, glm::dot(p - cam.origin(), cam.forward()));
        }
      }
      k[i] = depth <= 0.0 || cell * px_per_unit / depth > lod_pixels ? 1 : 0;
    }
  }
  return keep;
}

spatial::KdTree frame_tree(const amr::Hierarchy& h, const ResolvedFrame& rf) {
  // resolve() turns level of detail off for leaf-only hierarchies (no coarse data to fall back on).
  if (!(rf.desc.lod_pixels > 0.0)) return spatial::KdTree::build(h, rf.max_level);
  const CameraFrame cam(*rf.desc.camera, rf.desc.width, rf.desc.height);
  return spatial::KdTree::build(
      h, rf.max_level, spatial::KdTreeOptions{},
      lod_grids(h, cam, rf.desc.height, rf.desc.lod_pixels, rf.max_level));
}

} // namespace amrvr::render

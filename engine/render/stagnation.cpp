#include "render/stagnation.hpp"

#include "render/ray_walker.hpp"

#include <cmath>

namespace amrvr::render {

std::vector<SliceRun> slice_runs_along(const amr::Hierarchy& h, const spatial::KdTree& tree,
                                       const ResolvedFrame& rf, const Ray& ray) {
  std::vector<SliceRun> runs;
  if (!rf.desc.tf || !rf.desc.camera) return runs;
  const RayWalker walker(h, tree);
  const CameraFrame cam(*rf.desc.camera, rf.desc.width, rf.desc.height);
  const SlicePlanes planes = slice_planes(h, cam, rf.desc.samples_per_cell);
  const double g = glm::dot(ray.dir, planes.normal);
  if (!(g > 0.0)) return runs;
  std::vector<PatchSegment> segs;
  walker.patches_along(ray, segs);
  for (auto it = segs.rbegin(); it != segs.rend(); ++it) {
    const auto& patch = tree.patches()[static_cast<std::size_t>(it->patch)];
    const double alpha = max_grid_opacity(rf, h.grid(patch.grid));
    if (!(alpha > 0.0)) continue;
    const double step =
        planes.spacing[static_cast<std::size_t>(patch.grid.level)] / g; // along the ray
    const auto n = static_cast<std::int64_t>(std::floor((it->t1 - it->t0) / step + 0.5));
    // The double opacity, not the slicer's float one: the two differ far less than the binary16
    // ulps the prediction is about, and the simulation rounds it to float itself.
    if (n > 0) runs.push_back({corrected_opacity(alpha, step / rf.desc.reference_length), n});
  }
  return runs;
}

FrameStagnation predict_frame_float16_stagnation(const amr::Hierarchy& h,
                                                 const spatial::KdTree& tree,
                                                 const ResolvedFrame& rf, double tolerance) {
  FrameStagnation f;
  if (!rf.desc.tf || !rf.desc.camera || rf.desc.mode != RenderMode::Dvr) return f;
  const CameraFrame cam(*rf.desc.camera, rf.desc.width, rf.desc.height);
  const int w = rf.desc.width, ht = rf.desc.height;
  std::vector<std::pair<int, int>> pixels = {{w / 2, ht / 2}};
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i)
      pixels.push_back({(2 * i + 1) * w / 8, (2 * j + 1) * ht / 8});
  for (const auto& [x, y] : pixels) {
    const auto runs = slice_runs_along(h, tree, rf, cam.ray(x + 0.5, y + 0.5));
    const auto p = predict_float16_stagnation(runs, tolerance);
    if (p.accumulation.deficit > f.worst_deficit || f.pixel_x < 0) {
      f.worst_deficit = std::max(f.worst_deficit, p.accumulation.deficit);
      f.pixel_x = x;
      f.pixel_y = y;
    }
  }
  f.stagnates = f.worst_deficit > tolerance;
  return f;
}

FrameTarget choose_frame_target(const amr::Hierarchy& h, const spatial::KdTree& tree,
                                const ResolvedFrame& rf, TargetFormat asked, bool remedy) {
  FrameTarget t;
  t.target = asked;
  if (asked != TargetFormat::Rgba16f || !remedy) return t;
  switch (rf.desc.mode) {
  case RenderMode::Emission:
    t.target = TargetFormat::Rgba32f;
    t.reason = TargetReason::EmissionAdditive;
    break;
  case RenderMode::Dvr:
    if (!rf.desc.tf || rf.desc.tf->empty()) break;
    t.checked = true;
    t.prediction = predict_frame_float16_stagnation(h, tree, rf);
    if (t.prediction.stagnates) {
      t.target = TargetFormat::Rgba32f;
      t.reason = TargetReason::DvrStagnation;
    }
    break;
  case RenderMode::Mip:
    break;
  }
  return t;
}

} // namespace amrvr::render

#pragma once
// Whether an rgba16f target would stagnate for a whole frame (issue 7, hard case 1): the slice
// runs a few rays of the frame meet, fed to predict_float16_stagnation (opacity.hpp). A renderer
// calls this before drawing and switches the frame to rgba32f (or groups slices) when it says so.
// choose_frame_target is that rule for every mode, shared by the slicer and the cluster
// coordinator (which picks the wire precision of the frame's partial images from it).
#include "amr/hierarchy.hpp"
#include "render/frame.hpp"
#include "render/opacity.hpp"
#include "render/renderer_settings.hpp"
#include "spatial/kd_tree.hpp"

#include <vector>

namespace amrvr::render {

// The slice runs along `ray`, back to front: one per patch crossing, with that level's plane
// spacing along the ray and the largest opacity the TF gives the patch's grid value range
// (corrected to the spacing), so the prediction is for the most opaque material the patch can
// hold. Patches the TF makes invisible are left out. Needs a TF (dvr).
[[nodiscard]] std::vector<SliceRun> slice_runs_along(const amr::Hierarchy& h,
                                                     const spatial::KdTree& tree,
                                                     const ResolvedFrame& rf, const Ray& ray);

struct FrameStagnation {
  bool stagnates = false;
  double worst_deficit = 0.0;     // largest predicted float16 deficit over the sampled rays
  int pixel_x = -1, pixel_y = -1; // the ray that gave it
};

// Samples the centre pixel and a 4x4 grid of pixels; `tolerance` as in
// predict_float16_stagnation, rounding toward zero (the worse case Vulkan allows).
[[nodiscard]] FrameStagnation predict_frame_float16_stagnation(const amr::Hierarchy& h,
                                                               const spatial::KdTree& tree,
                                                               const ResolvedFrame& rf,
                                                               double tolerance = 2e-3);

// Why a frame is drawn into the target it is.
enum class TargetReason {
  AsAsked,       // not rgba16f, the remedy off, or rgba16f predicted to hold (dvr) or exact (mip)
  DvrStagnation, // dvr: predict_frame_float16_stagnation said rgba16f misses the tolerance
  EmissionAdditive, // emission under the remedy: always rgba32f
};
struct FrameTarget {
  TargetFormat target = TargetFormat::Rgba16f;
  TargetReason reason = TargetReason::AsAsked;
  bool checked = false;       // the dvr prediction ran
  FrameStagnation prediction; // when checked
};

// The target a frame is drawn into when `asked` is what the scene names and `remedy` is
// Float16Remedy::Auto. Only rgba16f changes:
// - dvr (with a TF): rgba32f where the prediction says rgba16f would stagnate;
// - emission: rgba32f, without a prediction. Its blend is a plain sum, and a float16 sum of n
//   slices rounded toward zero loses about n/2 ulps, so any ray of more than a few slices misses
//   2e-3 relative: a prediction would flag practically every frame (docs/numerics.md, case 1);
// - mip: as asked, since a maximum of float16 values only rounds once.
[[nodiscard]] FrameTarget choose_frame_target(const amr::Hierarchy& h, const spatial::KdTree& tree,
                                              const ResolvedFrame& rf, TargetFormat asked,
                                              bool remedy);

} // namespace amrvr::render

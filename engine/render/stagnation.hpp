#pragma once
// Whether an rgba16f target would stagnate for a whole frame (issue 7, hard case 1): the slice
// runs a few rays of the frame meet, fed to predict_float16_stagnation (opacity.hpp). A renderer
// calls this before drawing and switches the frame to rgba32f (or groups slices) when it says so.
#include "amr/hierarchy.hpp"
#include "render/frame.hpp"
#include "render/opacity.hpp"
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

} // namespace amrvr::render

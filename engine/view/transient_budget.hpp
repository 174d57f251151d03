#pragma once
// `amrvr view --budget-ms`: the frame-time budget picks the viewer's transient (moving) setting
// from the front `amrvr bench accuracy` measured (render/budget.hpp); the still frame stays at
// full quality (the still level, full resolution), however long it takes.
//
// The front says how accurate each level/sampling setting is and how long it took at its
// measured size; it says nothing about the cost in accuracy of a smaller image. So the choice
// keeps the resolution the user asked for while moving (--moving-scale, default 0.5) as long as
// something fits: at that scale, the most accurate point that fits the budget (choose_for_budget
// with the image scaled). When nothing fits there, the scale drops by steps of 1/sqrt(2) (half
// the pixels each) down to `min_scale`, and if even that does not fit, the fastest point at
// `min_scale` is taken (fits = false). When a point fits, the scale is then raised (by the same
// steps, up to 1) as far as that point still fits, so spare budget buys resolution.
//
// Candidates: points of the viewer's renderer only (it does not switch renderers per frame):
// "vulkan" rows measured on `device`, or the "cpu" rows; and no finer than the still level. The
// point's max level, samples per cell and sampling apply to moving frames; its target format and
// volume precision are the viewer's (they belong to the renderer the window keeps).
#include "render/budget.hpp"

#include <optional>
#include <string>
#include <vector>

namespace amrvr::view {

struct TransientChoice {
  render::FrontPoint point;  // its max_level is the transient level
  double scale = 0.5;        // moving resolution, fraction of the window
  double predicted_ms = 0.0; // the point's time scaled to the moving image
  bool fits = false;         // false: nothing fits; the fastest point at min_scale
};

struct TransientRequest {
  std::string renderer = "vulkan"; // the viewer's renderer: vulkan | cpu
  std::string device;              // Vulkan device name (ignored for cpu)
  int width = 0, height = 0;       // the window's framebuffer
  int still_level = 0;             // candidates are no finer
  double budget_ms = 0.0;          // > 0
  double preferred_scale = 0.5;    // --moving-scale, in (0, 1]
  double min_scale = 0.25;
};

// nullopt when the front holds no point the viewer can use (wrong renderer or device, or all
// finer than the still level); DataError for a budget or scale out of range.
[[nodiscard]] std::optional<TransientChoice>
choose_transient(const std::vector<render::FrontPoint>& front, const TransientRequest& request);

// "budget 100 ms while moving: level 1, 50 % resolution, 0.5 samples per cell, nearest sampling;
// predicted 80 ms, RMSE 0.012 against the full-hierarchy image" (with a note when nothing fits).
[[nodiscard]] std::string describe(const TransientChoice& choice, double budget_ms);

} // namespace amrvr::view

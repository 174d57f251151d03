#pragma once
// `--budget-ms` (issue 7): pick the most accurate setting that fits a frame-time budget from the
// front that `amrvr bench accuracy` measured on this device (its accuracy.csv). Frame times are
// scaled from the size they were measured at to the requested image by pixel count (slicing and
// ray casting both cost per pixel to first order); accuracy is the RMSE against the exact
// full-hierarchy image. Only rows marked on the Pareto front are candidates, and only those
// measured on the same device (the CPU renderer's rows count everywhere: they ran on this CPU).
#include "render/scene.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace amrvr::render {

struct FrontPoint {
  std::string renderer; // "vulkan" or "cpu"
  std::string device;   // device name as `bench accuracy` printed it; "cpu" for CPU rows
  double samples_per_cell = 1.0;
  std::string target;   // rgba16f | rgba8 | rgba32f; "-" for CPU rows
  std::string sampling; // nearest | linear
  int max_level = 0;
  int size = 0;                 // measured at size × size pixels
  std::string volume_precision; // float32 | float16
  double frame_ms = 0.0;
  double rmse_vs_full = 0.0;
};

// The Pareto rows of an accuracy.csv. DataError naming the file, line and column for a malformed
// file (missing columns, a number that is not one).
[[nodiscard]] std::vector<FrontPoint> read_accuracy_front(const std::filesystem::path& csv);

struct BudgetChoice {
  FrontPoint point;
  double predicted_ms = 0.0; // frame_ms scaled to the requested image size
  bool fits = false;         // false: nothing fits; this is the fastest point there is
};

// Among the points for `device` (and CPU rows), the lowest rmse_vs_full whose predicted time fits
// `budget_ms`; if none fits, the fastest. nullopt when the front has no point for this device.
[[nodiscard]] std::optional<BudgetChoice> choose_for_budget(const std::vector<FrontPoint>& front,
                                                            const std::string& device, int width,
                                                            int height, double budget_ms);

// Sets the scene's renderer, samples per cell, target, sampling, max level and volume precision
// to the point's.
void apply(const FrontPoint& point, Scene& scene);

} // namespace amrvr::render

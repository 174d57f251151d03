#pragma once
// The command-line options that describe a frame, shared by every command that makes frames
// (`render`, `cluster`, `view`), so a cluster frame and a single-process frame differ by one word
// of the command line. They translate into a render::Scene: `--scene FILE` first, then every
// option given explicitly on the command line overrides the file. All meaning lives in
// engine/render (scene.hpp, frame.hpp).
#include "render/scene.hpp"

#include <CLI/CLI.hpp>

#include <memory>
#include <optional>
#include <string>

namespace amrvr::app {

struct FrameOptions; // option storage, defined in frame_options.cpp

// Adds the positional DATASET (optional when --scene names one) and the frame options (camera,
// size, mode, sampling, TF, field, levels, quality, renderer settings, --scene, --save-scene,
// --stats, --out, --raw, --quiet) to `cmd`. The returned object outlives parsing.
[[nodiscard]] std::shared_ptr<FrameOptions> add_frame_options(CLI::App& cmd);

// After parsing: the scene the command line describes (writes --save-scene if given).
// `renderer_default`: the renderer without --renderer or a scene naming one; by default the
// build's (the slicer with Vulkan, else the CPU renderer). The cluster's is the slicer, which its
// nodes draw with wherever the coordinator was built without Vulkan.
[[nodiscard]] render::Scene
scene_from_command_line(const FrameOptions& o,
                        std::optional<render::RendererKind> renderer_default = std::nullopt);

// Output options, same meaning for every command.
struct OutputOptions {
  std::string out; // PNG
  std::string raw; // .npy float32 H×W×4
  bool stats = false;
  bool quiet = false;
  // --budget-ms: pick the most accurate setting of the measured front (render/budget.hpp) whose
  // frame time fits; 0: off. The front is `amrvr bench accuracy`'s CSV.
  double budget_ms = 0.0;
  std::string accuracy_front = "build/bench-accuracy/accuracy.csv";
};
[[nodiscard]] OutputOptions output_options(const FrameOptions& o);
// A command that writes one image needs --out and/or --raw: DataError naming both otherwise.
void require_image_output(const OutputOptions& out);
// Writes --raw (the image as float32 H×W×4 .npy) and --out (PNG for display: over `background`
// where the frame had a transfer function, the raw field as grey where `has_tf` is false), the
// same files from every command and renderer.
void write_image_outputs(const OutputOptions& out, const render::Image& image, bool has_tf,
                         const render::Vec3& background);

// Opt-in: --grid-overlay, the scene effect "grid_overlay", for a command that applies it to its
// images (render); scene_from_command_line then honours it like any other frame option.
void add_grid_overlay_option(CLI::App& cmd, FrameOptions& o);
// --budget-ms and --accuracy-front (OutputOptions::budget_ms): opt-in, only `render` applies them.
void add_budget_options(CLI::App& cmd, FrameOptions& o);

// Whether --renderer or --device was given on the command line. Without them the renderer is a
// default (the scene file's, else vulkan where built), and a command may fall back to the CPU
// renderer with a warning when there is no Vulkan device; with them a missing device is an error.
[[nodiscard]] bool renderer_given(const FrameOptions& o);

} // namespace amrvr::app

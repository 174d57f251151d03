#pragma once
// The options only `amrvr view` has (its frame options are every frame-making command's:
// apps/amrvr/frame_options.hpp), their rules, and what the viewer's parts get from them. Checked
// once, after parsing and before the data set is opened or a window or device comes up.
#include "render/scene.hpp"
#include "view/refinement.hpp"

#include <string>

namespace amrvr::view {

struct ViewerOptions {
  std::string camera_path, input_script, screenshot, frame_times;
  int frames = 0;
  int transient_level = -1;
  int load_delay_ms = 0; // hidden: a slow disk made deterministic, for tests of streamed loading
  std::string remote;    // --remote ENDPOINT: frames from `amrvr coordinator --serve`
  int jpeg_quality = 0;  // moving remote frames; 0: the server's default
  double remote_timeout_s = 30.0;
  double moving_scale = 0.5;
  double moving_lod = 0.0; // level of detail while moving (pixels; 0: the scene's lod_pixels)
  double rest_ms = 200.0;
  bool no_vsync = false;
  bool validation = false;
  bool grid = false;
  bool intermediate = false;
  bool hidden_help = false;
  // Hidden: print the scene the viewer would hand its frame source, and end before any window or
  // device comes up (tests: each setting given to `view` reaches the renderer).
  bool print_scene = false;
};

// The viewer's own rules, and those that tie its options to the scene it shows (--remote renders
// with the coordinator's Vulkan nodes and sends the TF by name): DataError naming the option and
// the value given. The refinement's own numbers (--moving-scale, --rest-ms, --transient-level)
// are checked by view::Refinement, against the data set's levels.
void check_viewer_options(const ViewerOptions& o, const render::Scene& scene);

// The multiresolution settings: `still_level` is the frame's max level (< 0: the finest).
[[nodiscard]] RefinementSettings refinement_settings(const ViewerOptions& o, int still_level);

} // namespace amrvr::view

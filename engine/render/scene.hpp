#pragma once
// A scene file: everything that makes one image, so every image can be reproduced. `render
// --scene`, the viewer (`C` prints one), `cluster` and the cluster wire (the WORK settings blob is
// a scene's JSON) share it. Command-line options override what a scene file says.
//
// Format (JSON, format_version 1; unknown keys are rejected so a typo never silently changes a
// picture; every key but "dataset" is optional and takes the FrameDescription default; null is
// the same as absent, so "camera": null is the default view, "center": null the domain centre,
// "range": null the field's range; scene_to_json writes every key, null included):
//   {
//     "format_version": 1,
//     "dataset": "preset:bubble" | "path/to/plotfile",   relative paths: to the scene file's folder
//                (or a time series, io/series.hpp: a directory of data sets, a glob, a list file)
//     "step": N,  the step of a time series (0, the default, for one data set)
//     "field": "density",
//     "size": [W, H],
//     "camera": {"projection": "perspective", "eye": [x,y,z], "center": [x,y,z], "up": [x,y,z],
//                "fov": 30}
//             | {"projection": "orthographic", "center": [..], "dir": [..], "up": [..],
//                "width": w, "height": h},
//     "transfer_function": {"preset": "viridis", "range": [lo, hi], "scale": "linear"|"log",
//                           "opacity": 0.2}
//                        | {"file": "tf.json", "range": [lo, hi], "scale": ..}
//                        | {"points": [...], "range": .., "scale": .., "entries": ..} (TF format),
//     "mode": "dvr"|"emission"|"mip", "sampling": "nearest"|"linear",
//     "max_level": L, "lod_pixels": p (> 0: each region at the coarsest level whose cells
//                  project to at most p pixels, render/level_of_detail.hpp; 0: exact),
//                  "samples_per_cell": s, "reference_length": r, "background": [r,g,b],
//     "renderer": {"name": "vulkan"|"cpu", "target": "rgba16f"|"rgba8"|"rgba32f",
//                  "volume_precision": "float"|"half", "gpu_memory_budget_mib": m,
//                  "cpu_integration": "exact"|"slice", "linear_steps": n, "threads": t,
//                  "device": "" | "N" | "name substring",
//                  "float16_remedy": "auto"|"off",  auto: an rgba16f dvr frame predicted to
//                                   stagnate, and every emission frame, is drawn into rgba32f
//                                   (render/stagnation.hpp, docs/numerics.md)
//                  "gpu_timeout_s": t},  a GPU submission longer than t seconds ends the frame
//                                   with an error once the device is idle (0: no limit)
//     "effects": ["grid_overlay"]   the AMR grid boxes drawn over the image
//     (render/grid_overlay.hpp);
//                                   any other entry is an error naming it
//   }
#include "amr/hierarchy.hpp"
#include "render/frame.hpp"
#include "render/renderer_settings.hpp"

#include <array>
#include <filesystem>
#include <optional>
#include <string>

namespace amrvr::render {

// How the scene names its transfer function; resolved against the data by frame_of().
struct TfSpec {
  std::string preset;      // a TransferFunction preset name, or
  std::string file;        // a TF JSON file (absolute, or relative to the scene file), or
  std::string inline_json; // a TF object in the TF file format (as text)
  std::optional<std::array<double, 2>> range; // none: the field range (preset) / the TF's own
  std::optional<TfScale> scale;
  double opacity = 0.2; // presets only
};

// Camera parts that follow the data set, filled in by frame_of(): the look-at point (perspective)
// or view-plane centre (orthographic) at the domain centre, the orthographic width the domain
// diagonal. In JSON these are the keys "center" / "width" absent or null.
struct CameraFromData {
  bool center = false;
  bool width = false;
};

struct Scene {
  std::string dataset;      // plotfile directory or preset:NAME[:SEED], or a time series
  int step = 0;             // of a time series (io::open_step)
  FrameDescription frame;   // camera, size, mode, sampling, field, levels, quality
  std::optional<TfSpec> tf; // none: FrameDescription's default for the mode
  RendererSettings renderer;
  CameraFromData camera_from_data; // only meaningful when frame.camera is set
  bool grid_overlay = false;       // effect "grid_overlay": draw_grid_overlay on the image
};

// Parses scene JSON; `origin` names the text in errors ("scene.json: camera.eye: expected 3
// numbers"). Relative dataset and TF file paths are resolved against `base_dir` when non-empty.
[[nodiscard]] Scene scene_from_json(const std::string& text, const std::string& origin,
                                    const std::filesystem::path& base_dir = {});
[[nodiscard]] Scene read_scene(const std::filesystem::path& path);
// Writes every field explicitly (defaults too), pretty-printed; read back gives an equal scene.
[[nodiscard]] std::string scene_to_json(const Scene& scene);
void write_scene(const std::filesystem::path& path, const Scene& scene);

// The scene's frame for data set `h`: the TF spec built against the field's range.
[[nodiscard]] FrameDescription frame_of(const Scene& scene, const amr::Hierarchy& h);

} // namespace amrvr::render

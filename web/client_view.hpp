#pragma once
// What one browser looks at (issue 19), without sockets: the page's JSON events applied to a
// client's view, and the scene a view renders. The web server (web_server.hpp) keeps one
// ClientView per browser and only moves text and frames; every rule about what an event means and
// which values are allowed lives here, so unit tests drive it with strings.
//
// The camera is the native viewer's: drags, the wheel and keys go through view::CameraController
// and the viewer's key map (view/key_map.hpp), so the page orbits exactly as `amrvr view` does and
// the page holds no camera mathematics of its own. The frame header names the camera it was drawn
// with, so a page (and a test) can reproduce any frame with `amrvr render`.
//
// An event is one JSON object; every key is optional and they apply in this order:
//   {"id": N,                          echoed in the frame's header (round trip in the page)
//    "size": [W, H],                   the canvas, in pixels
//    "camera": {"eye": [..], "center": [..], "up": [..], "fov": deg},   set the camera
//    "orbit": [dx, dy], "pan": [dx, dy], "zoom": steps,                 canvas pixels / wheel steps
//    "key": "x", "shift": bool,        a native viewer key (its input-script name)
//    "tf": {"preset": NAME | "scene", "range": [lo, hi] | null, "opacity": a},
//    "mode": "dvr" | "emission" | "mip", "max_level": L (-1: all),
//    "step": S,                        time steps: refused (no time series is served yet)
//    "moving": bool}                   true: a reduced JPEG; false (default): the full PNG
// Unknown keys, wrong types and values out of range throw DataError naming the key, and leave the
// view as it was (the event is applied to a copy).
#include "amr/hierarchy.hpp"
#include "render/scene.hpp"
#include "render/transfer_function.hpp"
#include "view/camera_controller.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace amrvr::web {

// What the server tells every page on connect, from the served scene and data set.
struct DataInfo {
  std::string dataset;
  std::string field;
  std::vector<std::string> fields;
  int finest_level = 0;
  // `field`'s range up to each level: a preset's range where the view names none (frame_of).
  std::vector<amr::FieldRange> field_range_by_level;
  render::Camera home;     // the scene's camera, resolved (perspective)
  render::Vec3 lo{}, hi{}; // the domain
  // The scene's own transfer function where it names a file or points ("scene" in the page).
  std::optional<render::TransferFunction> scene_tf;
  render::TfScale scale = render::TfScale::Linear; // presets' scale (the scene's)
};
// The served scene's facts. DataError where the scene's camera is orthographic: the page orbits a
// perspective camera.
[[nodiscard]] DataInfo data_info(const render::Scene& scene, const amr::Hierarchy& h);

struct ClientLimits {
  int min_size = 16;   // canvas pixels per axis
  int max_size = 4096; // canvas pixels per axis
};

class ClientView {
public:
  ClientView(const render::Scene& base, const DataInfo& info);

  // Applies one event (the text of a WebSocket message); DataError leaves the view unchanged.
  void apply(const std::string& json, const ClientLimits& limits = {});

  // The scene this view renders: the served scene with this client's camera, size (reduced by
  // `moving_scale` while moving), transfer function, mode and level.
  [[nodiscard]] render::Scene scene(const render::Scene& base, double moving_scale) const;

  [[nodiscard]] std::uint64_t id() const { return id_; }
  [[nodiscard]] bool moving() const { return moving_; }
  [[nodiscard]] const render::Camera& camera() const { return controller_.camera(); }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] const std::string& preset() const { return preset_; } // "scene": the scene's own
  [[nodiscard]] double opacity() const { return opacity_; }
  [[nodiscard]] render::RenderMode mode() const { return mode_; }
  [[nodiscard]] int max_level() const { return max_level_; }
  // The colour bar's range: the TF's own, or the field's for a preset without a range.
  [[nodiscard]] std::array<double, 2> tf_range() const;
  // 64 straight RGB samples of the frame's colours over tf_range(), as "rrggbb…" hex (grey for
  // the raw field of emission and mip without a TF).
  [[nodiscard]] std::string colour_bar() const;
  // The view as JSON (with the colour bar's field, range and colours): the frame header's "view"
  // and the hello message's.
  [[nodiscard]] std::string to_json() const;

private:
  void key(int code, int mods); // the native viewer's key map (view/key_map.hpp)

  const DataInfo* info_;
  view::CameraController controller_;
  std::uint64_t id_ = 0;
  bool moving_ = false;
  int width_ = 0, height_ = 0;
  std::string preset_; // a preset name, "scene" (the scene's own table) or "" (raw field)
  std::optional<std::array<double, 2>> range_;
  double opacity_ = 0.2;
  render::RenderMode mode_ = render::RenderMode::Dvr;
  int max_level_ = -1;
};

// The hello message a page gets on connect: the data set's facts, the presets and modes, the
// limits and the client's starting view.
[[nodiscard]] std::string hello_json(const DataInfo& info, const ClientView& view,
                                     const ClientLimits& limits, double moving_scale);
// {"type": "error", "id": N, "message": "..."}
[[nodiscard]] std::string error_json(std::uint64_t id, const std::string& message);

} // namespace amrvr::web

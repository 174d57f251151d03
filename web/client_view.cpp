#include "web/client_view.hpp"

#include "core/error.hpp"
#include "io/json_reader.hpp"
#include "view/key_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace amrvr::web {

namespace {

using io::Json;
using io::JsonReader;

constexpr const char* kOrigin = "message";
constexpr double kFlyStep = 0.02; // the native viewer's: 2% of the domain diagonal per key
constexpr double kOpacityFactor = 1.25;
constexpr int kColourBarSamples = 64;

Json camera_json(const render::Camera& c) {
  return Json{{"eye", c.eye}, {"center", c.center}, {"up", c.up}, {"fov", c.fov_y_deg}};
}

std::array<double, 2> pair_of(const JsonReader& r, const char* key) {
  const auto v = r.numbers(key, 2);
  if (!(v[0] < v[1])) r.fail(key, "expected [lo, hi] with lo < hi");
  return {v[0], v[1]};
}

} // namespace

DataInfo data_info(const render::Scene& scene, const amr::Hierarchy& h) {
  const render::ResolvedFrame rf = render::resolve(render::frame_of(scene, h), h);
  if (rf.desc.camera->projection != render::Projection::Perspective)
    throw DataError("the web page orbits a perspective camera: give --eye (or no camera), not "
                    "--ortho");
  DataInfo d;
  d.dataset = scene.dataset;
  d.field = rf.desc.field;
  d.fields = h.fields;
  d.finest_level = h.finest_level();
  for (int l = 0; l <= d.finest_level; ++l)
    d.field_range_by_level.push_back(render::field_range(h, rf.component, l));
  d.home = *rf.desc.camera;
  d.lo = h.prob_lo;
  d.hi = h.prob_hi;
  if (scene.tf && scene.tf->preset.empty()) d.scene_tf = rf.desc.tf;
  if (scene.tf && scene.tf->scale) d.scale = *scene.tf->scale;
  return d;
}

ClientView::ClientView(const render::Scene& base, const DataInfo& info)
    : info_(&info), controller_(info.home, info.lo, info.hi), width_(base.frame.width),
      height_(base.frame.height), mode_(base.frame.mode), max_level_(base.frame.max_level) {
  if (base.tf && !base.tf->preset.empty()) {
    preset_ = base.tf->preset;
    range_ = base.tf->range;
    opacity_ = base.tf->opacity;
  } else if (base.tf) {
    preset_ = "scene";
  } else if (mode_ == render::RenderMode::Dvr) {
    preset_ = "viridis"; // dvr's default (frame_of)
  }
}

void ClientView::apply(const std::string& text, const ClientLimits& limits) {
  const Json j = io::parse_json(text, kOrigin);
  const JsonReader r(j, kOrigin);
  if (!j.is_object()) r.fail("", "expected a JSON object");
  r.only({"id", "size", "camera", "orbit", "pan", "zoom", "key", "shift", "tf", "mode", "max_level",
          "step", "moving"});
  ClientView v = *this; // all or nothing
  if (r.has("id")) {
    const Json& id = r.at("id");
    if (!id.is_number_unsigned() || id.get<std::uint64_t>() > (std::uint64_t{1} << 53))
      r.fail("id", "expected an integer in [0, 2^53]");
    v.id_ = id.get<std::uint64_t>();
  }
  if (r.has("size")) {
    const auto s = r.numbers("size", 2);
    for (const double x : s)
      if (!(x >= limits.min_size && x <= limits.max_size && x == std::floor(x)))
        r.fail("size", "expected 2 integers in [" + std::to_string(limits.min_size) + ", " +
                           std::to_string(limits.max_size) + "]");
    v.width_ = static_cast<int>(s[0]);
    v.height_ = static_cast<int>(s[1]);
  }
  if (r.has("camera")) {
    const JsonReader c = r.object("camera");
    c.only({"eye", "center", "up", "fov"});
    const render::Camera cam =
        render::Camera::perspective(c.vec3("eye"), c.vec3("center"), c.vec3("up"), c.number("fov"));
    cam.validate("message: camera"); // throws DataError naming the degenerate part
    v.controller_.set_camera(cam);
  }
  if (r.has("orbit")) {
    const auto d = r.numbers("orbit", 2);
    v.controller_.orbit(d[0], d[1], v.height_);
  }
  if (r.has("pan")) {
    const auto d = r.numbers("pan", 2);
    v.controller_.pan(d[0], d[1], v.width_, v.height_);
  }
  if (r.has("zoom")) {
    const double z = r.number("zoom");
    if (!(std::abs(z) <= 100.0)) r.fail("zoom", "expected at most 100 wheel steps");
    v.controller_.zoom(z);
  }
  if (r.has("shift") && !r.at("shift").is_boolean()) r.fail("shift", "expected true or false");
  if (r.has("key")) {
    const std::string name = r.string("key");
    const std::optional<int> code = view::script_key_code(name);
    if (!code)
      r.fail("key", "expected a key of the native viewer (a letter, a digit, up, down, …)");
    const bool shift = r.has("shift") && r.at("shift").get<bool>();
    v.key(*code, shift ? view::keys::kModShift : 0);
  }
  if (r.has("tf")) {
    const JsonReader t = r.object("tf");
    t.only({"preset", "range", "opacity"});
    if (t.has("preset")) {
      const std::string p = t.string("preset");
      if (p == "scene" && !info_->scene_tf)
        t.fail("preset", "the served scene has no transfer function of its own");
      if (p != "scene" && !render::TransferFunction::is_preset(p))
        t.fail("preset", "expected \"scene\" or a preset, got \"" + p + "\"");
      v.preset_ = p;
    }
    if (t.json().contains("range")) {
      if (t.json().at("range").is_null())
        v.range_.reset();
      else
        v.range_ = pair_of(t, "range");
    }
    if (t.has("opacity")) {
      const double a = t.number("opacity");
      if (!(a >= 0.0 && a <= 1.0)) t.fail("opacity", "expected a number in [0, 1]");
      v.opacity_ = a;
    }
  }
  if (r.has("mode")) {
    const std::string m = r.string("mode");
    if (m != "dvr" && m != "emission" && m != "mip")
      r.fail("mode", "expected \"dvr\", \"emission\" or \"mip\", got \"" + m + "\"");
    v.mode_ = render::parse_render_mode(m);
  }
  if (r.has("max_level")) v.max_level_ = r.integer("max_level", -1, info_->finest_level);
  if (r.has("step")) r.fail("step", "this data set is not a time series");
  if (r.has("moving")) {
    if (!r.at("moving").is_boolean()) r.fail("moving", "expected true or false");
    v.moving_ = r.at("moving").get<bool>();
  }
  if (v.mode_ == render::RenderMode::Dvr && v.preset_.empty()) v.preset_ = "viridis";
  *this = std::move(v);
}

void ClientView::key(int code, int mods) {
  using view::ViewerAction;
  const int finest = info_->finest_level;
  const auto& presets = render::TransferFunction::preset_names();
  const auto cycle = [&](int step) {
    const auto it = std::find(presets.begin(), presets.end(), preset_);
    const int n = static_cast<int>(presets.size());
    const int i =
        it == presets.end() ? (step > 0 ? -1 : 0) : static_cast<int>(it - presets.begin());
    preset_ = presets[static_cast<std::size_t>(((i + step) % n + n) % n)];
  };
  switch (view::key_action(code, mods)) {
  case ViewerAction::FlyForward:
    controller_.fly(0, 0, kFlyStep);
    return;
  case ViewerAction::FlyBack:
    controller_.fly(0, 0, -kFlyStep);
    return;
  case ViewerAction::FlyLeft:
    controller_.fly(-kFlyStep, 0, 0);
    return;
  case ViewerAction::FlyRight:
    controller_.fly(kFlyStep, 0, 0);
    return;
  case ViewerAction::FlyUp:
    controller_.fly(0, kFlyStep, 0);
    return;
  case ViewerAction::FlyDown:
    controller_.fly(0, -kFlyStep, 0);
    return;
  case ViewerAction::ResetView:
    controller_.reset();
    return;
  case ViewerAction::LookAlongMinusX:
    controller_.snap_to_axis(0, false);
    return;
  case ViewerAction::LookAlongPlusX:
    controller_.snap_to_axis(0, true);
    return;
  case ViewerAction::LookAlongMinusY:
    controller_.snap_to_axis(1, false);
    return;
  case ViewerAction::LookAlongPlusY:
    controller_.snap_to_axis(1, true);
    return;
  case ViewerAction::LookAlongMinusZ:
    controller_.snap_to_axis(2, false);
    return;
  case ViewerAction::LookAlongPlusZ:
    controller_.snap_to_axis(2, true);
    return;
  case ViewerAction::StillLevelUp:
    max_level_ = max_level_ < 0 ? finest : std::min(finest, max_level_ + 1);
    return;
  case ViewerAction::StillLevelDown:
    max_level_ = std::max(0, (max_level_ < 0 ? finest : max_level_) - 1);
    return;
  case ViewerAction::NextTfPreset:
    cycle(1);
    return;
  case ViewerAction::PreviousTfPreset:
    cycle(-1);
    return;
  case ViewerAction::OpacityUp:
    opacity_ = std::clamp(opacity_ * kOpacityFactor, 1e-4, 1.0);
    return;
  case ViewerAction::OpacityDown:
    opacity_ = std::clamp(opacity_ / kOpacityFactor, 1e-4, 1.0);
    return;
  case ViewerAction::CycleMode:
    mode_ = mode_ == render::RenderMode::Dvr        ? render::RenderMode::Emission
            : mode_ == render::RenderMode::Emission ? render::RenderMode::Mip
                                                    : render::RenderMode::Dvr;
    return;
  default: // the window's own keys (target, vsync, screenshots, quit) mean nothing here
    return;
  }
}

render::Scene ClientView::scene(const render::Scene& base, double moving_scale) const {
  render::Scene s = base;
  s.frame.camera = controller_.camera();
  s.camera_from_data = {};
  const double f = moving_ ? moving_scale : 1.0;
  s.frame.width = std::max(1, static_cast<int>(std::lround(width_ * f)));
  s.frame.height = std::max(1, static_cast<int>(std::lround(height_ * f)));
  s.frame.mode = mode_;
  s.frame.max_level = max_level_;
  if (preset_ == "scene") {
    s.tf = base.tf;
  } else if (preset_.empty()) {
    s.tf.reset();
  } else {
    render::TfSpec spec;
    spec.preset = preset_;
    spec.range = range_;
    spec.scale = info_->scale;
    spec.opacity = opacity_;
    s.tf = spec;
  }
  return s;
}

std::array<double, 2> ClientView::tf_range() const {
  if (preset_ == "scene") return {info_->scene_tf->vmin(), info_->scene_tf->vmax()};
  if (range_) return *range_;
  const int l = max_level_ < 0 ? info_->finest_level : std::min(max_level_, info_->finest_level);
  const amr::FieldRange& fr = info_->field_range_by_level[static_cast<std::size_t>(l)];
  return {fr.min, fr.max};
}

std::string ClientView::colour_bar() const {
  const auto [lo, hi] = tf_range();
  std::optional<render::TransferFunction> tf;
  if (preset_ == "scene")
    tf = info_->scene_tf;
  else if (!preset_.empty() && lo < hi)
    tf = render::TransferFunction::preset(preset_, lo, hi, render::TfScale::Linear, 1.0);
  std::string out;
  for (int i = 0; i < kColourBarSamples; ++i) {
    const double u = (i + 0.5) / kColourBarSamples;
    render::Rgba c{u, u, u, 1.0};
    if (tf) c = tf->lookup(tf->vmin() + u * (tf->vmax() - tf->vmin()));
    for (int k = 0; k < 3; ++k) {
      char hex[3];
      std::snprintf(hex, sizeof hex, "%02x",
                    static_cast<unsigned>(std::lround(std::clamp(c[k], 0.0, 1.0) * 255.0)));
      out += hex;
    }
  }
  return out;
}

std::string ClientView::to_json() const {
  const auto range = tf_range();
  const Json j{
      {"id", id_},
      {"size", {width_, height_}},
      {"camera", camera_json(controller_.camera())},
      {"tf",
       {{"preset", preset_},
        {"range", range_ ? Json{(*range_)[0], (*range_)[1]} : Json(nullptr)},
        {"opacity", opacity_}}},
      {"colour_bar",
       {{"field", info_->field}, {"range", {range[0], range[1]}}, {"colours", colour_bar()}}},
      {"mode", render::to_string(mode_)},
      {"max_level", max_level_},
      {"moving", moving_}};
  return j.dump();
}

std::string hello_json(const DataInfo& info, const ClientView& view, const ClientLimits& limits,
                       double moving_scale) {
  const Json j{{"type", "hello"},
               {"dataset", info.dataset},
               {"field", info.field},
               {"fields", info.fields},
               {"finest_level", info.finest_level},
               {"presets", render::TransferFunction::preset_names()},
               {"scene_tf", info.scene_tf.has_value()},
               {"modes", {"dvr", "emission", "mip"}},
               {"time_steps", 1},
               {"limits", {{"min_size", limits.min_size}, {"max_size", limits.max_size}}},
               {"moving_scale", moving_scale},
               {"view", Json::parse(view.to_json())}};
  return j.dump();
}

std::string error_json(std::uint64_t id, const std::string& message) {
  return Json{{"type", "error"}, {"id", id}, {"message", message}}.dump();
}

} // namespace amrvr::web

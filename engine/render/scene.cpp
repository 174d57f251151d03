// Scene files (scene.hpp). Parsing walks the JSON with a key path ("camera.eye") so every error
// names the file, the key and what was expected; unknown keys are errors at every level. The
// transfer function is kept as a specification (TfSpec) and built against the data only in
// frame_of(), because a preset's default range is the field's range in the data set.
#include "render/scene.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/json_reader.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>

namespace amrvr::render {

namespace {

using io::Json;

constexpr int kFormatVersion = 1;

// Key paths, unknown keys and error style shared with the other JSON files (io/json_reader.hpp).
using Reader = io::JsonReader;

std::string resolve_path(const std::string& p, const std::filesystem::path& base_dir) {
  if (p.empty() || base_dir.empty()) return p;
  const std::filesystem::path path(p);
  if (path.is_absolute()) return p;
  return (base_dir / path).lexically_normal().string();
}

TfScale parse_scale(const Reader& r, const char* key) {
  const std::string s = r.string(key);
  if (s == "linear") return TfScale::Linear;
  if (s == "log") return TfScale::Log;
  r.fail(key, "expected \"linear\" or \"log\", got \"" + s + "\"");
}

void read_camera(const Reader& c, Scene& scene) {
  if (!c.has("projection")) c.fail("projection", "missing (\"perspective\" or \"orthographic\")");
  const std::string projection = c.string("projection");
  Camera cam;
  const Vec3 up = c.has("up") ? c.vec3("up") : kDefaultUp;
  if (std::hypot(up[0], up[1], up[2]) == 0.0) c.fail("up", "the up vector must not be zero");
  scene.camera_from_data.center = !c.has("center");
  const Vec3 center = c.has("center") ? c.vec3("center") : Vec3{0, 0, 0};
  if (projection == "perspective") {
    c.only({"projection", "eye", "center", "up", "fov"});
    if (!c.has("eye")) c.fail("eye", "missing (a perspective camera needs an eye point)");
    const double fov = c.has("fov") ? c.number("fov") : 30.0;
    if (!(fov > 0.0 && fov < 180.0))
      c.fail("fov", "expected degrees in (0, 180), got " + c.at("fov").dump());
    cam = Camera::perspective(c.vec3("eye"), center, up, fov);
  } else if (projection == "orthographic") {
    c.only({"projection", "center", "dir", "up", "width", "height"});
    const Vec3 dir = c.has("dir") ? c.vec3("dir") : kDefaultViewDir;
    if (std::hypot(dir[0], dir[1], dir[2]) == 0.0)
      c.fail("dir", "the view direction must not be zero");
    scene.camera_from_data.width = !c.has("width");
    const double width = c.has("width") ? c.number("width") : 1.0;
    if (!(width > 0.0)) c.fail("width", "expected a positive width, got " + c.at("width").dump());
    const double height = c.has("height") ? c.number("height") : 0.0;
    if (!(height >= 0.0))
      c.fail("height",
             "expected a positive height (or 0: width·H/W), got " + c.at("height").dump());
    cam = Camera::orthographic(center, dir, up, width, height);
  } else {
    c.fail("projection",
           "expected \"perspective\" or \"orthographic\", got \"" + projection + "\"");
  }
  // What can be checked without the data (the domain centre may still be missing).
  if (!scene.camera_from_data.center) {
    try {
      cam.validate("camera");
    } catch (const DataError& e) {
      throw DataError(c.origin() + ": " + e.what());
    }
  }
  scene.frame.camera = cam;
}

TfSpec read_tf(const Reader& t, const std::filesystem::path& base_dir) {
  TfSpec spec;
  auto read_range_scale = [&] {
    if (t.has("range")) {
      const auto r = t.numbers("range", 2);
      if (r[1] < r[0]) t.fail("range", "max < min in " + t.at("range").dump());
      spec.range = std::array<double, 2>{r[0], r[1]};
    }
    if (t.has("scale")) spec.scale = parse_scale(t, "scale");
  };
  if (t.json().contains("preset")) {
    t.only({"preset", "range", "scale", "opacity"});
    spec.preset = t.string("preset");
    if (!TransferFunction::is_preset(spec.preset)) {
      std::string names;
      for (const auto& n : TransferFunction::preset_names())
        names += (names.empty() ? "" : ", ") + n;
      t.fail("preset", "unknown preset \"" + spec.preset + "\" (presets: " + names + ")");
    }
    read_range_scale();
    if (t.has("opacity")) {
      spec.opacity = t.number("opacity");
      if (!(spec.opacity >= 0.0 && spec.opacity <= 1.0))
        t.fail("opacity", "expected a value in [0, 1], got " + t.at("opacity").dump());
    }
  } else if (t.json().contains("file")) {
    t.only({"file", "range", "scale"});
    spec.file = resolve_path(t.string("file"), base_dir);
    if (spec.file.empty()) t.fail("file", "expected a file name, got \"\"");
    read_range_scale();
  } else if (t.json().contains("points")) {
    // The TF file format inline: its own range and scale are part of it.
    spec.inline_json = t.json().dump();
    (void)TransferFunction::from_json(spec.inline_json, t.origin() + ": " + t.key_path(""));
  } else {
    t.fail("", "expected \"preset\", \"file\" or \"points\" (an inline transfer function)");
  }
  return spec;
}

void read_renderer(const Reader& r, RendererSettings& s) {
  r.only({"name", "target", "volume_precision", "gpu_memory_budget_mib", "cpu_integration",
          "linear_steps", "threads", "device", "float16_remedy", "gpu_timeout_s", "segments"});
  // r.where(key) names the place for renderer_settings.hpp's parsers and checks:
  // "scene.json: renderer.target".
  if (r.has("name")) s.name = parse_renderer_kind(r.string("name"), r.where("name"));
  if (r.has("target")) s.target = parse_target_format(r.string("target"), r.where("target"));
  if (r.has("volume_precision"))
    s.volume_precision =
        parse_volume_precision(r.string("volume_precision"), r.where("volume_precision"));
  if (r.has("cpu_integration"))
    s.cpu_integration =
        parse_cpu_integration(r.string("cpu_integration"), r.where("cpu_integration"));
  if (r.has("float16_remedy"))
    s.float16_remedy = parse_float16_remedy(r.string("float16_remedy"), r.where("float16_remedy"));
  if (r.has("segments"))
    s.segments = parse_slice_segments(r.string("segments"), r.where("segments"));
  if (r.has("gpu_memory_budget_mib"))
    s.gpu_memory_budget_mib = check_gpu_memory_budget_mib(r.number("gpu_memory_budget_mib"),
                                                          r.where("gpu_memory_budget_mib"));
  if (r.has("gpu_timeout_s"))
    s.gpu_timeout_s = check_gpu_timeout_s(r.number("gpu_timeout_s"), r.where("gpu_timeout_s"));
  // Integers: the reader refuses a non-integer, the setting's rule its range.
  constexpr long kIntLo = std::numeric_limits<int>::min(), kIntHi = std::numeric_limits<int>::max();
  if (r.has("linear_steps"))
    s.linear_steps =
        check_linear_steps(r.integer("linear_steps", kIntLo, kIntHi), r.where("linear_steps"));
  if (r.has("threads"))
    s.threads = check_threads(r.integer("threads", kIntLo, kIntHi), r.where("threads"));
  if (r.has("device")) s.device = r.string("device");
}

const char* scale_name(TfScale s) {
  return s == TfScale::Log ? "log" : "linear";
}

// A transfer function in the TF file format, control points as data values.
Json tf_json(const TransferFunction& tf) {
  Json points = Json::array();
  const double l0 = tf.scale() == TfScale::Log ? std::log10(tf.vmin()) : tf.vmin();
  const double l1 = tf.scale() == TfScale::Log ? std::log10(tf.vmax()) : tf.vmax();
  for (const auto& p : tf.points()) {
    const double l = l0 + p.u * (l1 - l0);
    const double value = tf.scale() == TfScale::Log ? std::pow(10.0, l) : l;
    points.push_back(
        {{"value", value}, {"r", p.rgba[0]}, {"g", p.rgba[1]}, {"b", p.rgba[2]}, {"a", p.rgba[3]}});
  }
  return {{"range", Json::array({tf.vmin(), tf.vmax()})},
          {"scale", scale_name(tf.scale())},
          {"entries", tf.entries()},
          {"points", points}};
}

TransferFunction apply_overrides(TransferFunction tf, const TfSpec& spec) {
  if (!spec.range && !spec.scale) return tf;
  const double lo = spec.range ? (*spec.range)[0] : tf.vmin();
  const double hi = spec.range ? (*spec.range)[1] : tf.vmax();
  return tf.with_range(lo, hi, spec.scale.value_or(tf.scale()));
}

// Pretty-printed with arrays of scalars on one line ("eye": [2.2, 1.8, 2.6]), so a scene reads
// like the documentation's examples.
void pretty(const Json& j, int indent, std::string& out) {
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  if (j.is_object() && !j.empty()) {
    out += "{\n";
    std::size_t k = 0;
    for (const auto& [key, value] : j.items()) {
      out += pad + Json(key).dump() + ": ";
      pretty(value, indent + 2, out);
      out += ++k < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "}";
  } else if (j.is_array() &&
             std::any_of(j.begin(), j.end(), [](const Json& v) { return v.is_structured(); })) {
    out += "[\n";
    for (std::size_t k = 0; k < j.size(); ++k) {
      out += pad;
      pretty(j[k], indent + 2, out);
      out += k + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "]";
  } else if (j.is_array()) {
    out += "[";
    for (std::size_t k = 0; k < j.size(); ++k)
      out += (k ? ", " : "") + j[k].dump();
    out += "]";
  } else {
    out += j.dump();
  }
}

} // namespace

Scene scene_from_json(const std::string& text, const std::string& origin,
                      const std::filesystem::path& base_dir) {
  const Json j = io::parse_json(text, origin);
  if (!j.is_object()) throw DataError(origin + ": expected a JSON object at the top level");
  const Reader r(j, origin, "");
  r.only({"format_version", "dataset", "step", "field", "size", "camera", "transfer_function",
          "mode", "sampling", "max_level", "lod_pixels", "samples_per_cell", "reference_length",
          "background", "renderer", "effects"});
  if (r.has("format_version") && r.integer("format_version", 0, 1 << 30) != kFormatVersion)
    r.fail("format_version", "this amrvr reads format_version " + std::to_string(kFormatVersion) +
                                 ", got " + r.at("format_version").dump());
  Scene s;
  if (!r.has("dataset")) r.fail("dataset", "missing (a plotfile directory or preset:NAME[:SEED])");
  s.dataset = r.string("dataset");
  if (s.dataset.empty())
    r.fail("dataset", "expected a plotfile directory or preset:NAME[:SEED], got \"\"");
  if (!base_dir.empty()) s.dataset = io::absolute_dataset(s.dataset, base_dir);
  if (r.has("step")) s.step = r.integer("step", 0, 1 << 30);
  if (r.has("field")) s.frame.field = r.string("field");
  if (r.has("size")) {
    const Json& v = r.at("size");
    if (!v.is_array() || v.size() != 2) r.fail("size", "expected [W, H], got " + v.dump());
    const Json wh = Json::object({{"W", v[0]}, {"H", v[1]}});
    const Reader pair(wh, origin, "size");
    s.frame.width = pair.integer("W", 1, 65536);
    s.frame.height = pair.integer("H", 1, 65536);
  }
  if (r.has("camera")) read_camera(r.object("camera"), s);
  if (r.has("transfer_function")) s.tf = read_tf(r.object("transfer_function"), base_dir);
  try {
    if (r.has("mode")) s.frame.mode = parse_render_mode(r.string("mode"));
    if (r.has("sampling")) s.frame.sampling = parse_sampling(r.string("sampling"));
  } catch (const DataError& e) {
    throw DataError(origin + ": " + e.what()); // "mode: expected dvr, emission or mip, got 'x'"
  }
  if (r.has("max_level")) s.frame.max_level = r.integer("max_level", -1, 1 << 20);
  if (r.has("lod_pixels"))
    s.frame.lod_pixels = check_lod_pixels(r.number("lod_pixels"), r.where("lod_pixels"));
  if (r.has("samples_per_cell")) {
    s.frame.samples_per_cell = r.number("samples_per_cell");
    if (!(s.frame.samples_per_cell > 0.0 && s.frame.samples_per_cell <= 1024.0))
      r.fail("samples_per_cell",
             "expected a number in (0, 1024], got " + r.at("samples_per_cell").dump());
  }
  if (r.has("reference_length")) {
    s.frame.reference_length = r.number("reference_length");
    if (!(s.frame.reference_length >= 0.0))
      r.fail("reference_length", "expected a positive length (0: one level-0 cell), got " +
                                     r.at("reference_length").dump());
  }
  if (r.has("background")) s.frame.background = r.vec3("background");
  if (r.has("renderer")) read_renderer(r.object("renderer"), s.renderer);
  if (r.has("effects")) {
    const Json& e = r.at("effects");
    if (!e.is_array()) r.fail("effects", "expected an array, got " + e.dump());
    for (std::size_t k = 0; k < e.size(); ++k) {
      if (e[k] == "grid_overlay") {
        s.grid_overlay = true;
        continue;
      }
      r.fail("effects[" + std::to_string(k) + "]",
             "unknown effect " + e[k].dump() + " (effects: \"grid_overlay\")");
    }
  }
  return s;
}

Scene read_scene(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path.string() + ": cannot open scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return scene_from_json(ss.str(), path.string(),
                         path.parent_path().empty() ? std::filesystem::path(".")
                                                    : path.parent_path());
}

std::string scene_to_json(const Scene& s) {
  Json j;
  j["format_version"] = kFormatVersion;
  j["dataset"] = s.dataset;
  j["step"] = s.step;
  j["field"] = s.frame.field.empty() ? Json(nullptr) : Json(s.frame.field);
  j["size"] = Json::array({s.frame.width, s.frame.height});
  if (!s.frame.camera) {
    j["camera"] = nullptr;
  } else {
    const Camera& c = *s.frame.camera;
    const Json center = s.camera_from_data.center ? Json(nullptr) : Json(c.center);
    if (c.projection == Projection::Perspective) {
      j["camera"] = {{"projection", "perspective"},
                     {"eye", Json(c.eye)},
                     {"center", center},
                     {"up", Json(c.up)},
                     {"fov", c.fov_y_deg}};
    } else {
      j["camera"] = {{"projection", "orthographic"},
                     {"center", center},
                     {"dir", Json(c.view_dir)},
                     {"up", Json(c.up)},
                     {"width", s.camera_from_data.width ? Json(nullptr) : Json(c.width)},
                     {"height", c.height}};
    }
  }
  if (!s.tf) {
    j["transfer_function"] = nullptr;
  } else {
    const TfSpec& t = *s.tf;
    const Json range = t.range ? Json::array({(*t.range)[0], (*t.range)[1]}) : Json(nullptr);
    const Json scale = t.scale ? Json(scale_name(*t.scale)) : Json(nullptr);
    if (!t.preset.empty()) {
      j["transfer_function"] = {
          {"preset", t.preset}, {"range", range}, {"scale", scale}, {"opacity", t.opacity}};
    } else if (!t.file.empty()) {
      j["transfer_function"] = {{"file", t.file}, {"range", range}, {"scale", scale}};
    } else if (!t.range && !t.scale) {
      j["transfer_function"] = Json::parse(t.inline_json);
    } else {
      // An inline TF with a range/scale override (a command line's --tf-range on an inline
      // scene TF): written as the TF it makes, control points as values in the new range.
      j["transfer_function"] = tf_json(
          apply_overrides(TransferFunction::from_json(t.inline_json, "transfer_function"), t));
    }
  }
  j["mode"] = to_string(s.frame.mode);
  j["sampling"] = to_string(s.frame.sampling);
  j["max_level"] = s.frame.max_level;
  j["lod_pixels"] = s.frame.lod_pixels;
  j["samples_per_cell"] = s.frame.samples_per_cell;
  j["reference_length"] = s.frame.reference_length;
  j["background"] = Json(s.frame.background);
  const RendererSettings& r = s.renderer;
  j["renderer"] = {{"name", to_string(r.name)},
                   {"target", to_string(r.target)},
                   {"volume_precision", to_string(r.volume_precision)},
                   {"gpu_memory_budget_mib", r.gpu_memory_budget_mib},
                   {"cpu_integration", to_string(r.cpu_integration)},
                   {"linear_steps", r.linear_steps},
                   {"threads", r.threads},
                   {"device", r.device},
                   {"float16_remedy", to_string(r.float16_remedy)},
                   {"gpu_timeout_s", r.gpu_timeout_s},
                   {"segments", to_string(r.segments)}};
  j["effects"] = s.grid_overlay ? Json::array({"grid_overlay"}) : Json::array();
  std::string text;
  pretty(j, 0, text);
  return text + "\n";
}

void write_scene(const std::filesystem::path& path, const Scene& scene) {
  const std::string text = scene_to_json(scene);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path.string() + ": cannot write scene file");
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": error writing scene file");
}

FrameDescription frame_of(const Scene& scene, const amr::Hierarchy& h) {
  FrameDescription f = scene.frame;
  if (h.num_levels() == 0 || h.fields.empty()) throw DataError(h.name + ": no levels or no fields");
  if (f.camera) {
    if (scene.camera_from_data.center) f.camera->center = 0.5 * (h.prob_lo + h.prob_hi);
    if (scene.camera_from_data.width && f.camera->projection == Projection::Orthographic)
      f.camera->width = glm::length(h.prob_hi - h.prob_lo);
    f.camera->validate(f.camera->projection == Projection::Perspective ? "perspective camera"
                                                                       : "orthographic camera");
  }
  if (!scene.tf) return f;
  const TfSpec& t = *scene.tf;
  if (!t.preset.empty()) {
    // A preset spans the field's range over the levels drawn unless the scene names one; a log
    // scale cannot start at or below zero, so it then starts six decades below the top.
    const int component = h.field_index(f.field.empty() ? h.fields.front() : f.field);
    double lo = 0.0, hi = 0.0;
    if (t.range) {
      lo = (*t.range)[0];
      hi = (*t.range)[1];
    } else {
      const auto r = field_range(h, component, f.max_level);
      lo = r.min;
      hi = r.max;
      if (t.scale == TfScale::Log && lo <= 0.0) lo = hi > 0.0 ? hi * 1e-6 : 1.0;
    }
    f.tf = TransferFunction::preset(t.preset, lo, hi, t.scale.value_or(TfScale::Linear), t.opacity);
  } else if (!t.file.empty()) {
    f.tf = apply_overrides(TransferFunction::from_file(t.file), t);
  } else {
    f.tf =
        apply_overrides(TransferFunction::from_json(t.inline_json, "scene transfer_function"), t);
  }
  return f;
}

} // namespace amrvr::render

// Scene files (engine/render/scene.hpp): round trip, one error per key naming it, relative paths,
// the transfer function built against the data the way the documentation says, and every example
// scene in docs/scenes parses and resolves.
#include "render/scene.hpp"

#include "support/temp_dir.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace amrvr;
using render::Scene;

namespace {

render::TfSpec tf_spec(const std::string& preset, const std::string& file = "",
                       const std::string& inline_json = "") {
  render::TfSpec t;
  t.preset = preset;
  t.file = file;
  t.inline_json = inline_json;
  return t;
}

Scene full_scene() {
  Scene s;
  s.dataset = "/data/plt00100";
  s.frame.field = "vorticity";
  s.frame.width = 320;
  s.frame.height = 200;
  s.frame.camera = render::Camera::perspective({2.1, 1.7, 2.5}, {0.5, 0.5, 1.25}, {0, 0, 1}, 37.5);
  s.tf = tf_spec("inferno");
  s.tf->range = std::array<double, 2>{0.1, 7.25};
  s.tf->scale = render::TfScale::Log;
  s.tf->opacity = 0.35;
  s.frame.mode = render::RenderMode::Emission;
  s.frame.sampling = render::Sampling::Linear;
  s.frame.max_level = 1;
  s.frame.samples_per_cell = 2.0;
  s.frame.reference_length = 0.0625;
  s.frame.background = {0.1, 0.2, 0.3};
  s.renderer = {.name = render::RendererKind::Cpu,
                .target = render::TargetFormat::Rgba32f,
                .volume_precision = render::VolumePrecision::Half,
                .gpu_memory_budget_mib = 333.5,
                .cpu_integration = render::CpuIntegration::Slice,
                .linear_steps = 5,
                .threads = 3,
                .device = "llvm",
                .float16_remedy = render::Float16Remedy::Off,
                .segments = render::SliceSegments::Cells};
  return s;
}

void check_same(const Scene& a, const Scene& b) {
  CHECK(a.dataset == b.dataset);
  CHECK(a.frame.field == b.frame.field);
  CHECK(a.frame.width == b.frame.width);
  CHECK(a.frame.height == b.frame.height);
  REQUIRE(a.frame.camera.has_value() == b.frame.camera.has_value());
  if (a.frame.camera) {
    const auto &ca = *a.frame.camera, &cb = *b.frame.camera;
    CHECK(ca.projection == cb.projection);
    CHECK(ca.eye == cb.eye);
    CHECK(ca.center == cb.center);
    CHECK(ca.up == cb.up);
    CHECK(ca.fov_y_deg == cb.fov_y_deg);
    if (ca.projection == render::Projection::Orthographic) {
      CHECK(ca.view_dir == cb.view_dir);
      CHECK(ca.width == cb.width);
      CHECK(ca.height == cb.height);
    }
  }
  CHECK(a.camera_from_data.center == b.camera_from_data.center);
  CHECK(a.camera_from_data.width == b.camera_from_data.width);
  REQUIRE(a.tf.has_value() == b.tf.has_value());
  if (a.tf) {
    CHECK(a.tf->preset == b.tf->preset);
    CHECK(a.tf->file == b.tf->file);
    CHECK(a.tf->inline_json == b.tf->inline_json);
    CHECK(a.tf->range == b.tf->range);
    CHECK(a.tf->scale == b.tf->scale);
    CHECK(a.tf->opacity == b.tf->opacity);
  }
  CHECK(a.frame.mode == b.frame.mode);
  CHECK(a.frame.sampling == b.frame.sampling);
  CHECK(a.frame.max_level == b.frame.max_level);
  CHECK(a.frame.samples_per_cell == b.frame.samples_per_cell);
  CHECK(a.frame.reference_length == b.frame.reference_length);
  CHECK(a.frame.background == b.frame.background);
  CHECK(a.renderer.name == b.renderer.name);
  CHECK(a.renderer.target == b.renderer.target);
  CHECK(a.renderer.volume_precision == b.renderer.volume_precision);
  CHECK(a.renderer.gpu_memory_budget_mib == b.renderer.gpu_memory_budget_mib);
  CHECK(a.renderer.cpu_integration == b.renderer.cpu_integration);
  CHECK(a.renderer.linear_steps == b.renderer.linear_steps);
  CHECK(a.renderer.threads == b.renderer.threads);
  CHECK(a.renderer.device == b.renderer.device);
  CHECK(a.renderer.float16_remedy == b.renderer.float16_remedy);
  CHECK(a.renderer.segments == b.renderer.segments);
  CHECK(a.grid_overlay == b.grid_overlay);
}

void write_text(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// Equal tables: the same transfer function.
void check_same_tf(const render::TransferFunction& a, const render::TransferFunction& b) {
  CHECK(a.vmin() == b.vmin());
  CHECK(a.vmax() == b.vmax());
  CHECK(a.scale() == b.scale());
  REQUIRE(a.entries() == b.entries());
  for (int i = 0; i < a.entries(); ++i)
    for (int c = 0; c < 4; ++c)
      CHECK(a.table()[i][c] == b.table()[i][c]);
}

} // namespace

TEST_CASE("scene: scene_to_json then scene_from_json gives the same scene") {
  std::vector<Scene> scenes;
  scenes.push_back(full_scene());
  {
    Scene s; // every default: the default view, no TF
    s.dataset = "preset:small:7";
    scenes.push_back(s);
  }
  {
    Scene s = full_scene(); // orthographic with centre and width from the data
    s.frame.camera = render::Camera::orthographic({0, 0, 0}, {0.1, -1, 0.2}, {0, 0, 1}, 1.0, 0.75);
    s.camera_from_data = {.center = true, .width = true};
    s.tf.emplace();
    s.tf->file = "/tmp/tf.json";
    s.tf->range = std::array<double, 2>{1.0, 2.0};
    s.grid_overlay = true;
    scenes.push_back(s);
  }
  {
    Scene s = full_scene(); // perspective looking at the domain centre; inline TF
    s.camera_from_data.center = true;
    s.frame.camera->center = {0, 0, 0};
    s.tf = tf_spec("", "",
                   R"({"range":[0.0,2.0],"scale":"linear","entries":64,)"
                   R"("points":[{"value":0.5,"r":1.0,"g":0.0,"b":0.0,"a":0.5}]})");
    scenes.push_back(s);
  }
  for (const Scene& s : scenes) {
    const std::string text = render::scene_to_json(s);
    CAPTURE(text);
    const Scene back = render::scene_from_json(text, "round-trip.json");
    check_same(s, back);
    CHECK(render::scene_to_json(back) == text);
  }
  // Every key is written, null included (the documented "defaults too").
  const std::string text = render::scene_to_json(scenes[1]);
  for (const char* key :
       {"\"format_version\"", "\"field\": null", "\"camera\": null", "\"transfer_function\": null",
        "\"renderer\"", "\"cpu_integration\"", "\"effects\": []"})
    CHECK_MESSAGE(text.find(key) != std::string::npos, key);
}

TEST_CASE("scene: every bad key is an error naming the file and the key path") {
  struct Bad {
    std::string json, expected;
  };
  const std::string d = R"("dataset": "preset:small")";
  const std::vector<Bad> bad = {
      {"[1, 2]", "expected a JSON object"},
      {"{", "not valid JSON"},
      {"{}", "dataset: missing"},
      {R"({"dataset": 3})", "dataset: expected a string"},
      {"{" + d + R"(, "colour": 1})", "colour: unknown key"},
      {"{" + d + R"(, "format_version": 2})", "format_version: this amrvr reads format_version 1"},
      {"{" + d + R"(, "size": [0, 10]})", "size.W: expected an integer in 1..65536"},
      {"{" + d + R"(, "size": [10, 1.5]})", "size.H: expected an integer"},
      {"{" + d + R"(, "size": 64})", "size: expected [W, H]"},
      {"{" + d + R"(, "field": 1})", "field: expected a string"},
      {"{" + d + R"(, "camera": 1})", "camera: expected an object"},
      {"{" + d + R"(, "camera": {"eye": [1,2,3]}})", "camera.projection: missing"},
      {"{" + d + R"(, "camera": {"projection": "fisheye"}})", "camera.projection: expected"},
      {"{" + d + R"(, "camera": {"projection": "perspective"}})", "camera.eye: missing"},
      {"{" + d + R"(, "camera": {"projection": "perspective", "eye": [1, 2]}})",
       "camera.eye: expected 3 numbers"},
      {"{" + d + R"(, "camera": {"projection": "perspective", "eye": [1,2,3], "fvo": 3}})",
       "camera.fvo: unknown key"},
      {"{" + d + R"(, "camera": {"projection": "perspective", "eye": [1,2,3], "dir": [1,0,0]}})",
       "camera.dir: unknown key"},
      {"{" + d + R"(, "camera": {"projection": "perspective", "eye": [1,2,3], "fov": 200}})",
       "camera.fov: expected degrees"},
      {"{" + d + R"(, "camera": {"projection": "perspective", "eye": [1,2,3], "up": [0,0,0]}})",
       "camera.up: the up vector must not be zero"},
      {"{" + d + R"(, "camera": {"projection": "perspective", "eye": [1,1,1], "center": [1,1,1]}})",
       "coincide"},
      {"{" + d + R"(, "camera": {"projection": "orthographic", "dir": [0,0,0]}})",
       "camera.dir: the view direction must not be zero"},
      {"{" + d + R"(, "camera": {"projection": "orthographic", "width": -1}})",
       "camera.width: expected a positive width"},
      {"{" + d + R"(, "camera": {"projection": "orthographic", "height": -1}})", "camera.height"},
      {"{" + d + R"(, "camera": {"projection": "orthographic", "eye": [1,2,3]}})",
       "camera.eye: unknown key"},
      {"{" + d + R"(, "transfer_function": {"range": [0, 1]}})",
       "transfer_function: expected \"preset\", \"file\" or \"points\""},
      {"{" + d + R"(, "transfer_function": {"preset": "jet"}})",
       "transfer_function.preset: unknown preset \"jet\""},
      {"{" + d + R"(, "transfer_function": {"preset": "grey", "range": [2, 1]}})",
       "transfer_function.range: max < min"},
      {"{" + d + R"(, "transfer_function": {"preset": "grey", "range": [0]}})",
       "transfer_function.range: expected 2 numbers"},
      {"{" + d + R"(, "transfer_function": {"preset": "grey", "scale": "ln"}})",
       "transfer_function.scale: expected \"linear\" or \"log\""},
      {"{" + d + R"(, "transfer_function": {"preset": "grey", "opacity": 2}})",
       "transfer_function.opacity: expected a value in [0, 1]"},
      {"{" + d + R"(, "transfer_function": {"preset": "grey", "file": "x.json"}})",
       "transfer_function.file: unknown key"},
      {"{" + d + R"(, "transfer_function": {"file": 3}})",
       "transfer_function.file: expected a string"},
      {"{" + d + R"(, "transfer_function": {"points": []}})", "transfer_function"},
      {"{" + d +
           R"(, "transfer_function": {"points": [{"value": 1, "r": 1, "g": 1, "b": 1, "a": 1}], "colour": 1}})",
       "transfer_function"},
      {"{" + d + R"(, "mode": "xray"})", "mode: expected dvr, emission or mip"},
      {"{" + d + R"(, "sampling": "cubic"})", "sampling: expected nearest or linear"},
      {"{" + d + R"(, "max_level": -2})", "max_level: expected an integer"},
      {"{" + d + R"(, "samples_per_cell": 0})", "samples_per_cell: expected a number in (0, 1024]"},
      {"{" + d + R"(, "reference_length": -1})", "reference_length: expected a positive length"},
      {"{" + d + R"(, "background": [0, 0]})", "background: expected 3 numbers"},
      {"{" + d + R"(, "renderer": {"name": "opengl"}})",
       "renderer.name: expected vulkan or cpu, got 'opengl'"},
      {"{" + d + R"(, "renderer": {"target": "rgb565"}})",
       "renderer.target: expected rgba16f, rgba8 or rgba32f"},
      {"{" + d + R"(, "renderer": {"volume_precision": "double"}})", "renderer.volume_precision"},
      {"{" + d + R"(, "renderer": {"gpu_memory_budget_mib": 0}})",
       "renderer.gpu_memory_budget_mib: expected a positive"},
      {"{" + d + R"(, "renderer": {"cpu_integration": "fast"}})",
       "renderer.cpu_integration: expected exact or slice"},
      {"{" + d + R"(, "renderer": {"float16_remedy": "sometimes"}})",
       "renderer.float16_remedy: expected auto or off"},
      {"{" + d + R"(, "renderer": {"segments": "midpoint"}})",
       "renderer.segments: expected exact, classic, cells or preintegrated"},
      {"{" + d + R"(, "renderer": {"linear_steps": 0}})",
       "renderer.linear_steps: expected 1..1024 sub-steps per cell, got 0"},
      {"{" + d + R"(, "renderer": {"threads": 5000}})",
       "renderer.threads: expected a thread count in 0..1024 (0: all cores), got 5000"},
      {"{" + d + R"(, "renderer": {"device": 1}})", "renderer.device: expected a string"},
      {"{" + d + R"(, "renderer": {"gpu": 1}})", "renderer.gpu: unknown key"},
      {"{" + d + R"(, "effects": {}})", "effects: expected an array"},
      {"{" + d + R"(, "effects": ["fog"]})", "effects[0]: unknown effect \"fog\""},
      {"{" + d + R"(, "effects": ["grid_overlay", 3]})", "effects[1]: unknown effect 3"},
  };
  for (const auto& b : bad) {
    CAPTURE(b.json);
    std::string message;
    try {
      (void)render::scene_from_json(b.json, "bad.json");
    } catch (const DataError& e) {
      message = e.what();
    }
    CAPTURE(message);
    CHECK(message.rfind("bad.json: ", 0) == 0);
    CHECK(message.find(b.expected) != std::string::npos);
  }
}

TEST_CASE("scene: relative paths are relative to the scene file's folder") {
  test::TempDir dir("amrvr-scene");
  write_text(dir / "scenes/a.json",
             R"({"dataset": "../data/plt00100", "transfer_function": {"file": "tf/t.json"}})");
  const Scene s = render::read_scene(dir / "scenes/a.json");
  CHECK(s.dataset == (dir / "data/plt00100").lexically_normal().string());
  REQUIRE(s.tf.has_value());
  CHECK(s.tf->file == (dir / "scenes/tf/t.json").lexically_normal().string());
  // Absolute paths and presets are kept; without a base folder nothing is rewritten.
  const Scene abs = render::scene_from_json(
      R"({"dataset": "/abs/plt", "transfer_function": {"file": "/abs/t.json"}})", "x.json",
      dir.path());
  CHECK(abs.dataset == "/abs/plt");
  CHECK(abs.tf->file == "/abs/t.json");
  CHECK(
      render::scene_from_json(R"({"dataset": "preset:bubble:3"})", "x.json", dir.path()).dataset ==
      "preset:bubble:3");
  CHECK(render::scene_from_json(R"({"dataset": "rel/plt"})", "x.json").dataset == "rel/plt");
  // A missing scene file names itself.
  CHECK_THROWS_WITH_AS((void)render::read_scene(dir / "nope.json"),
                       doctest::Contains("nope.json: cannot open scene file"), DataError);
}

TEST_CASE("scene: frame_of builds the transfer function and the camera from the data") {
  const amr::Hierarchy h = gen::make_preset("small");
  const auto range = render::field_range(h, 0);
  Scene s;
  s.dataset = "preset:small";
  // A preset spans the field's range.
  s.tf = tf_spec("magma");
  s.tf->opacity = 0.4;
  auto f = render::frame_of(s, h);
  REQUIRE(f.tf.has_value());
  check_same_tf(*f.tf, render::TransferFunction::preset("magma", range.min, range.max,
                                                        render::TfScale::Linear, 0.4));
  // ... or the scene's range; log scale.
  s.tf->range = std::array<double, 2>{1.5, 2.5};
  s.tf->scale = render::TfScale::Log;
  f = render::frame_of(s, h);
  check_same_tf(*f.tf,
                render::TransferFunction::preset("magma", 1.5, 2.5, render::TfScale::Log, 0.4));
  // A file, with the range override stretching its points (TransferFunction::with_range).
  const std::string file = std::string(AMRVR_TEST_DATA_DIR) + "/tf/density_ramp.json";
  s.tf = tf_spec("", file);
  check_same_tf(*render::frame_of(s, h).tf, render::TransferFunction::from_file(file));
  s.tf->range = std::array<double, 2>{1.0, 3.0};
  check_same_tf(*render::frame_of(s, h).tf,
                render::TransferFunction::from_file(file).with_range(1.0, 3.0));
  // Inline: the TF file format itself.
  s.tf = tf_spec(
      "", "", R"({"range": [1, 3], "points": [{"value": 2, "r": 1, "g": 0, "b": 0, "a": 0.3}]})");
  check_same_tf(*render::frame_of(s, h).tf,
                render::TransferFunction::from_json(s.tf->inline_json, "x"));
  // No TF stays none (resolve() gives dvr its default).
  s.tf.reset();
  CHECK_FALSE(render::frame_of(s, h).tf.has_value());

  // Camera parts from the data: the domain centre and diagonal.
  s.frame.camera = render::Camera::orthographic({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 1.0);
  s.camera_from_data = {.center = true, .width = true};
  f = render::frame_of(s, h);
  CHECK(f.camera->center == render::Vec3{0.5 * (h.prob_lo[0] + h.prob_hi[0]),
                                         0.5 * (h.prob_lo[1] + h.prob_hi[1]),
                                         0.5 * (h.prob_lo[2] + h.prob_hi[2])});
  CHECK(f.camera->width == doctest::Approx(glm::length(h.prob_hi - h.prob_lo)));
  // A perspective eye at the domain centre is caught once the centre is known.
  s.frame.camera = render::Camera::perspective({0.5, 0.5, 0.5}, {0, 0, 0}, {0, 0, 1}, 30);
  s.camera_from_data = {.center = true, .width = false};
  CHECK_THROWS_WITH_AS((void)render::frame_of(s, h), doctest::Contains("coincide"), DataError);
}

TEST_CASE("scene: every example in docs/scenes parses and resolves against its data set") {
  const std::filesystem::path dir = std::filesystem::path(AMRVR_SOURCE_DIR) / "docs/scenes";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".json") files.push_back(e.path());
  REQUIRE(files.size() >= 4);
  const amr::Hierarchy bubble = gen::make_preset("bubble");
  bool modes[3] = {false, false, false};
  bool ortho = false;
  for (const auto& p : files) {
    CAPTURE(p);
    const Scene s = render::read_scene(p);
    CHECK(s.dataset == "preset:bubble");
    const render::ResolvedFrame rf = render::resolve(render::frame_of(s, bubble), bubble);
    CHECK(rf.desc.tf.has_value());
    modes[static_cast<int>(s.frame.mode)] = true;
    ortho =
        ortho || (s.frame.camera && s.frame.camera->projection == render::Projection::Orthographic);
    // Written back and read again: the same text (the documented round trip).
    const std::string text = render::scene_to_json(s);
    CHECK(render::scene_to_json(render::scene_from_json(text, p.string())) == text);
  }
  CHECK(modes[0]);
  CHECK(modes[1]);
  CHECK(modes[2]);
  CHECK(ortho);

  // The log scale over a field that reaches 0 starts six decades below its top.
  Scene s;
  s.dataset = "preset:bubble";
  s.frame.field = "vorticity";
  s.tf = tf_spec("grey");
  s.tf->scale = render::TfScale::Log;
  const auto r = render::field_range(bubble, bubble.field_index("vorticity"));
  REQUIRE(r.min <= 0.0);
  check_same_tf(
      *render::frame_of(s, bubble).tf,
      render::TransferFunction::preset("grey", r.max * 1e-6, r.max, render::TfScale::Log, 0.2));
}

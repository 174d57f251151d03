// view::check_viewer_options and view::refinement_settings: the rules of the options only `view`
// has, each bad value named with the option and the value given, without a window.
#include "view/viewer_options.hpp"

#include "core/error.hpp"
#include "view/refinement.hpp"

#include <doctest/doctest.h>

#include <limits>
#include <string>

namespace view = amrvr::view;
namespace render = amrvr::render;

namespace {

// The DataError message of check_viewer_options (or of the refinement made from the options);
// "" where they pass.
std::string viewer_option_error(const view::ViewerOptions& o, const render::Scene& s = {}) {
  try {
    view::check_viewer_options(o, s);
    const view::Refinement r(view::refinement_settings(o, -1), 2);
  } catch (const amrvr::DataError& e) {
    return e.what();
  }
  return "";
}

} // namespace

TEST_CASE("viewer options: the defaults and good values pass") {
  CHECK(viewer_option_error({}) == "");
  view::ViewerOptions o;
  o.frames = 3;
  o.screenshot = "shot.png";
  o.moving_lod = 2.0;
  o.jpeg_quality = 100;
  o.remote_timeout_s = 0.5;
  o.load_delay_ms = 10;
  CHECK(viewer_option_error(o) == "");
  view::ViewerOptions scripted;
  scripted.screenshot = "shot.png";
  scripted.camera_path = "path.json"; // a path or a script ends the run too
  CHECK(viewer_option_error(scripted) == "");
  scripted.camera_path.clear();
  scripted.input_script = "input.txt";
  CHECK(viewer_option_error(scripted) == "");
}

TEST_CASE("viewer options: each bad value is named with its option and the value given") {
  const auto error_with = [](auto&& change) {
    view::ViewerOptions o;
    change(o);
    return viewer_option_error(o);
  };
  CHECK(error_with([](auto& o) { o.frames = -1; }) == "--frames: expected a number >= 0, got -1");
  CHECK(error_with([](auto& o) { o.load_delay_ms = -5; }) ==
        "--load-delay-ms: expected a number >= 0, got -5");
  CHECK(error_with([](auto& o) { o.screenshot = "x.png"; }) ==
        "--screenshot needs a scripted run that ends by itself: add --frames N or --camera-path "
        "FILE");
  // The same rule and words as --lod and a scene's lod_pixels.
  CHECK(error_with([](auto& o) { o.moving_lod = -1.0; }) ==
        "--moving-lod: expected a number of pixels >= 0 (0: off), got -1");
  CHECK(error_with([](auto& o) { o.moving_lod = std::numeric_limits<double>::infinity(); }) ==
        "--moving-lod: expected a number of pixels >= 0 (0: off), got inf");
  CHECK(error_with([](auto& o) { o.jpeg_quality = 101; }) ==
        "--jpeg-quality: expected 1..100 (0: the server's), got 101");
  CHECK(error_with([](auto& o) { o.jpeg_quality = -1; }) ==
        "--jpeg-quality: expected 1..100 (0: the server's), got -1");
  CHECK(error_with([](auto& o) { o.remote_timeout_s = 0.0; }) ==
        "--remote-timeout: expected seconds in (0, 86400], got 0");
  CHECK(error_with([](auto& o) { o.remote_timeout_s = 1e9; }) ==
        "--remote-timeout: expected seconds in (0, 86400], got 1e+09");
  // The refinement's numbers, checked where the refinement is made from the options.
  CHECK(error_with([](auto& o) { o.moving_scale = 0.0; })
            .find("--moving-scale: expected a number "
                  "in (0, 1], got 0") == 0);
  CHECK(error_with([](auto& o) { o.rest_ms = -1.0; }) ==
        "--rest-ms: expected a non-negative number");
  CHECK(error_with([](auto& o) { o.transient_level = 3; }) ==
        "--transient-level 3: the data set's finest level is 2");
}

TEST_CASE("viewer options: --remote takes the Vulkan renderer and a TF by name") {
  view::ViewerOptions o;
  o.remote = "tcp://127.0.0.1:5556";
  render::Scene s;
  CHECK(viewer_option_error(o, s) == "");
  s.renderer.name = render::RendererKind::Cpu;
  CHECK(viewer_option_error(o, s) == "view --remote: the coordinator renders with its Vulkan "
                                     "nodes; --renderer cpu is local only");
  s.renderer.name = render::RendererKind::Vulkan;
  s.tf.emplace();
  s.tf->preset = "viridis";
  CHECK(viewer_option_error(o, s) == "");
  s.tf->preset.clear();
  s.tf->file = "tf.json";
  CHECK(viewer_option_error(o, s) ==
        "view --remote: transfer-function files stay local; use a TF preset (--tf NAME) or a "
        "scene with inline \"points\"");
  o.remote.clear(); // local: both are fine
  s.renderer.name = render::RendererKind::Cpu;
  CHECK(viewer_option_error(o, s) == "");
}

TEST_CASE("viewer options: the refinement gets the still level and each moving setting") {
  view::ViewerOptions o;
  o.transient_level = 1;
  o.moving_scale = 0.25;
  o.rest_ms = 350.0;
  o.intermediate = true;
  const view::RefinementSettings r = view::refinement_settings(o, 2);
  CHECK(r.still_level == 2);
  CHECK(r.transient_level == 1);
  CHECK(r.moving_scale == 0.25);
  CHECK(r.rest_seconds == doctest::Approx(0.35));
  CHECK(r.intermediate_stage);
  const view::RefinementSettings d = view::refinement_settings({}, -1);
  CHECK(d.still_level == -1);
  CHECK(d.transient_level == -1);
  CHECK(d.moving_scale == 0.5);
  CHECK(d.rest_seconds == doctest::Approx(0.2));
  CHECK(!d.intermediate_stage);
}

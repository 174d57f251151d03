// Camera paths and input scripts for scripted viewer runs: parsing, errors that name the file and
// field, and interpolation against closed-form orbits.
#include "view/camera_path.hpp"
#include "view/input_script.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <string>

using namespace amrvr;
using render::Vec3;

namespace {

std::string error_of(const std::string& json) {
  try {
    (void)view::CameraPath::from_json(json, "p.json");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

std::string script_error_of(const std::string& text) {
  try {
    (void)view::parse_input_script(text, "s.txt");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

} // namespace

TEST_CASE("camera path: a quarter orbit in two key frames stays on the circle") {
  const auto p = view::CameraPath::from_json(R"({"format_version": 1, "keyframes": [
      {"frame": 0,  "eye": [2, 0, 0], "center": [0, 0, 0]},
      {"frame": 10, "eye": [0, 2, 0], "center": [0, 0, 0], "up": [0, 0, 1], "fov": 40}]})",
                                             "p.json");
  CHECK(p.last_frame() == 10);
  for (int k = 0; k <= 10; ++k) {
    const auto c = p.at(k);
    const double a = std::numbers::pi / 2 * k / 10.0;
    CHECK(c.eye[0] == doctest::Approx(2 * std::cos(a)));
    CHECK(c.eye[1] == doctest::Approx(2 * std::sin(a)));
    CHECK(c.eye[2] == doctest::Approx(0.0));
    CHECK(c.fov_y_deg == doctest::Approx(30.0 + 10.0 * k / 10.0));
  }
  CHECK(p.at(-5).eye == Vec3{2, 0, 0});
  CHECK(p.at(50).eye[1] == doctest::Approx(2.0));
}

TEST_CASE("camera path: the center moves linearly and the distance changes linearly") {
  const auto p = view::CameraPath::from_json(R"({"format_version": 1, "keyframes": [
      {"frame": 0, "eye": [1, 0, 0], "center": [0, 0, 0]},
      {"frame": 4, "eye": [4, 0, 1], "center": [1, 0, 1]}]})",
                                             "p.json");
  const auto c = p.at(2);
  CHECK(c.center[0] == doctest::Approx(0.5));
  CHECK(c.center[2] == doctest::Approx(0.5));
  CHECK(glm::length(c.eye - c.center) == doctest::Approx(2.0));
}

TEST_CASE("camera path: bad files name the field") {
  CHECK(error_of("[1]").find("p.json: expected a JSON object") == 0);
  CHECK(error_of(R"({"format_version": 2, "keyframes": []})").find("format_version") !=
        std::string::npos);
  CHECK(error_of(R"({"format_version": 1, "keyframes": []})").find("at least one") !=
        std::string::npos);
  CHECK(
      error_of(
          R"({"format_version": 1, "keyframes": [{"frame": 0, "eye": [1, 0], "center": [0, 0, 0]}]})")
          .find("keyframes[0].eye: expected 3 numbers") != std::string::npos);
  CHECK(
      error_of(
          R"({"format_version": 1, "keyframes": [{"frame": 0, "eye": [1, 0, 0], "center": [0, 0, 0], "zoom": 1}]})")
          .find("keyframes[0].zoom: unknown key") != std::string::npos);
  CHECK(
      error_of(
          R"({"format_version": 1, "keyframes": [{"frame": 3, "eye": [1, 0, 0], "center": [0, 0, 0]},
                    {"frame": 3, "eye": [2, 0, 0], "center": [0, 0, 0]}]})")
          .find("keyframes[1].frame: frames must increase") != std::string::npos);
  CHECK(
      error_of(
          R"({"format_version": 1, "keyframes": [{"frame": 0, "eye": [0, 0, 0], "center": [0, 0, 0]}]})")
          .find("keyframes[0]") != std::string::npos);
  CHECK(error_of("{").find("not valid JSON") != std::string::npos);
  CHECK_THROWS_AS(view::CameraPath::read("/nonexistent/path.json"), DataError);
}

TEST_CASE("input script: every event kind, comments, shift, default steps") {
  const auto ev = view::parse_input_script("# a comment\n"
                                           "0 key R\n"
                                           "0 key shift+x   # look along +x\n"
                                           "2 drag left 10 20 110 20\n"
                                           "2 drag right 0 0 5 5 3\n"
                                           "3 scroll -1.5\n"
                                           "4 resize 320 200\n"
                                           "\n"
                                           "9 quit\n",
                                           "s.txt");
  REQUIRE(ev.size() == 7);
  CHECK(ev[0].kind == view::InputKind::Key);
  CHECK(ev[0].key == "r");
  CHECK_FALSE(ev[0].shift);
  CHECK(ev[1].shift);
  CHECK(ev[1].key == "x");
  CHECK(ev[2].kind == view::InputKind::Drag);
  CHECK(ev[2].button == view::MouseButton::Left);
  CHECK(ev[2].x1 == 110.0);
  CHECK(ev[2].steps == 8);
  CHECK(ev[3].steps == 3);
  CHECK(ev[4].scroll == -1.5);
  CHECK(ev[5].width == 320);
  CHECK(ev[5].height == 200);
  CHECK(ev[6].kind == view::InputKind::Quit);
  CHECK(ev[6].frame == 9);
  CHECK(ev[6].line == 9);
}

TEST_CASE("input script: errors name the line") {
  CHECK(script_error_of("x key r").find("s.txt line 1: expected a frame number") == 0);
  CHECK(script_error_of("1 key r\n0 key r").find("s.txt line 2: frame 0 comes after frame 1") == 0);
  CHECK(script_error_of("0 key nosuchkey").find("unknown key name 'nosuchkey'") !=
        std::string::npos);
  CHECK(script_error_of("0 drag left 1 2 3").find("drag: expected BUTTON") != std::string::npos);
  CHECK(script_error_of("0 drag top 1 2 3 4").find("expected button left") != std::string::npos);
  CHECK(script_error_of("0 resize 0 10").find("resize: expected W H") != std::string::npos);
  CHECK(script_error_of("0 jump").find("unknown event 'jump'") != std::string::npos);
  CHECK(script_error_of("0").find("expected an event") != std::string::npos);
  CHECK_THROWS_AS(view::read_input_script("/nonexistent/script.txt"), DataError);
}

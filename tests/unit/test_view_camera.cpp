// The viewer's camera controller (engine/view/camera_controller.hpp) against geometry worked out
// by hand: orbits keep the distance and turn by the documented angle, pan keeps the point under
// the cursor under the cursor (checked through CameraFrame's own projection), zoom scales the
// distance by 0.9 per step, snapping puts the eye on the axis.
#include "view/camera_controller.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace amrvr;
using render::Camera;
using render::Vec3;

namespace {

Camera home() {
  return Camera::perspective({0, -4, 0}, {0, 0, 0}, {0, 0, 1}, 30.0);
}

double angle_between(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
}

// Pixel x, y of world point p (ray-based inverse of CameraFrame::ray for a perspective camera).
std::array<double, 2> pixel_of(const Camera& c, int w, int h, const Vec3& p) {
  const render::CameraFrame f(c, w, h);
  const Vec3 v = p - f.origin();
  const double z = glm::dot(v, f.forward());
  const double x = glm::dot(v, f.right()) / z / f.half_w();
  const double y = glm::dot(v, f.true_up()) / z / f.half_h();
  return {(x + 1) / 2 * w, (1 - y) / 2 * h};
}

} // namespace

TEST_CASE("view camera: a horizontal drag of half the viewport height orbits 90 degrees about up") {
  view::CameraController c(home(), {-1, -1, -1}, {1, 1, 1});
  const auto before = c.camera();
  c.orbit(50.0, 0.0, 100); // pi/100 per pixel -> 90 degrees
  const auto after = c.camera();
  CHECK(glm::length(after.eye - after.center) == doctest::Approx(4.0));
  CHECK(angle_between(before.eye - before.center, after.eye - after.center) ==
        doctest::Approx(std::numbers::pi / 2));
  CHECK(after.eye[2] == doctest::Approx(0.0).epsilon(1e-12)); // stayed in the horizontal plane
  CHECK(after.center == before.center);
  CHECK(c.revision() == 1);
  // Dragging right moves the scene right: the viewer goes left, to -x.
  CHECK(after.eye[0] < -3.9);
}

TEST_CASE("view camera: vertical orbit raises the eye and stops short of the pole") {
  view::CameraController c(home(), {-1, -1, -1}, {1, 1, 1});
  c.orbit(0.0, 25.0, 100); // 45 degrees up
  const auto a = c.camera();
  CHECK(std::asin(a.eye[2] / 4.0) == doctest::Approx(std::numbers::pi / 4));
  c.orbit(0.0, 1000.0, 100); // far past the pole
  const auto b = c.camera();
  const double elevation = std::asin(b.eye[2] / glm::length(b.eye - b.center));
  CHECK(elevation == doctest::Approx(std::numbers::pi / 2 - std::numbers::pi / 180));
  CHECK_NOTHROW(b.validate());
}

TEST_CASE("view camera: pan keeps the point at the center's depth under the cursor") {
  view::CameraController c(home(), {-1, -1, -1}, {1, 1, 1});
  const int w = 200, h = 100;
  const Vec3 p{0, 0, 0}; // the look-at point, at the center's depth
  const auto px0 = pixel_of(c.camera(), w, h, p);
  c.pan(30.0, -12.0, w, h);
  const auto px1 = pixel_of(c.camera(), w, h, p);
  CHECK(px1[0] - px0[0] == doctest::Approx(30.0));
  CHECK(px1[1] - px0[1] == doctest::Approx(-12.0));
  CHECK(glm::length(c.camera().eye - c.camera().center) == doctest::Approx(4.0));
}

TEST_CASE("view camera: zoom, fly, reset and snap") {
  view::CameraController c(home(), {0, 0, 0}, {3, 4, 0}); // diagonal 5
  c.zoom(2.0);
  CHECK(c.distance() == doctest::Approx(4.0 * 0.81));
  c.zoom(-2.0);
  CHECK(c.distance() == doctest::Approx(4.0));
  c.zoom(1e6); // clamped, never onto the center
  CHECK(c.distance() > 0.0);
  c.reset();
  CHECK(c.camera().eye == home().eye);
  c.fly(0.0, 0.0, 0.1); // forward (+y) by 0.1 diagonals
  CHECK(c.camera().eye[1] == doctest::Approx(-4.0 + 0.5));
  CHECK(c.camera().center[1] == doctest::Approx(0.5));
  c.fly(0.2, 0.0, 0.0); // right = forward x up = +x
  CHECK(c.camera().eye[0] == doctest::Approx(1.0));
  c.snap_to_axis(2, false); // look along -z from above, up +y
  const auto s = c.camera();
  CHECK(s.center == Vec3{1.5, 2, 0});
  CHECK(s.eye[0] == doctest::Approx(1.5));
  CHECK(s.eye[1] == doctest::Approx(2.0));
  CHECK(s.eye[2] == doctest::Approx(4.0));
  CHECK(s.up == Vec3{0, 1, 0});
  c.snap_to_axis(0, true); // look along +x from -x
  CHECK(c.camera().eye[0] == doctest::Approx(1.5 - 4.0));
  CHECK_THROWS_AS(c.snap_to_axis(3, false), DataError);
}

TEST_CASE("view camera: orthographic cameras orbit their direction and zoom their width") {
  const Camera o = Camera::orthographic({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 2.0);
  view::CameraController c(o, {-1, -1, -1}, {1, 1, 1});
  c.orbit(50.0, 0.0, 100);
  CHECK(angle_between(c.camera().view_dir, {0, 1, 0}) == doctest::Approx(std::numbers::pi / 2));
  c.zoom(1.0);
  CHECK(c.camera().width == doctest::Approx(1.8));
}

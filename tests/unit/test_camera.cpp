// Camera conventions: orientation, pixel centres, and agreement of rays with the GPU matrices.
#include "render/camera.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace amrvr;
using render::Camera;
using render::CameraFrame;
using render::Vec3;

namespace {

// Pixel coordinates of world point p through world_to_clip (Vulkan viewport 0,0,W,H).
std::array<double, 3> project(const CameraFrame& cam, const Vec3& p, double n, double f) {
  const auto m = cam.world_to_clip(n, f);
  const auto c = m * glm::dvec4(p, 1.0);
  const double x = c[0] / c[3], y = c[1] / c[3], z = c[2] / c[3];
  return {(x + 1) / 2 * cam.width_px(), (y + 1) / 2 * cam.height_px(), z};
}

} // namespace

TEST_CASE(
    "Camera: the centre ray hits the look-at point, row 0 is the up side, column 0 the left") {
  const Camera c = Camera::perspective({0, -5, 0}, {0, 0, 0}, {0, 0, 1}, 60.0);
  const CameraFrame cam(c, 40, 20);
  const auto mid = cam.ray(20.0, 10.0);
  CHECK(mid.origin == Vec3{0, -5, 0});
  CHECK(mid.dir[1] == doctest::Approx(1.0));
  CHECK(std::abs(mid.dir[0]) < 1e-15);
  CHECK(mid.t_min == 0.0);
  // Top-left pixel: up (+z) and left (-x, since right = forward × up = +y × +z = +x).
  const auto tl = cam.ray(0.5, 0.5);
  CHECK(tl.dir[2] > 0.0);
  CHECK(tl.dir[0] < 0.0);
  // The top edge of the image is at exactly half the vertical fov.
  const auto top = cam.ray(20.0, 0.0);
  CHECK(std::atan2(top.dir[2], top.dir[1]) == doctest::Approx(M_PI / 6));
  // Horizontal half-angle from the aspect ratio.
  const auto right = cam.ray(40.0, 10.0);
  CHECK(right.dir[0] / right.dir[1] == doctest::Approx(2 * std::tan(M_PI / 6)));
}

TEST_CASE(
    "Camera: orthographic rays are parallel, start on the centre plane and extend backwards") {
  const Camera c = Camera::orthographic({1, 2, 3}, {0, 0, -2}, {0, 1, 0}, 4.0);
  const CameraFrame cam(c, 8, 4); // height = 4 * 4 / 8 = 2
  const auto r00 = cam.ray(0.5, 0.5);
  CHECK(r00.dir == Vec3{0, 0, -1});
  CHECK(std::isinf(r00.t_min));
  CHECK(r00.t_min < 0);
  // right = f × up = (0,0,-1) × (0,1,0) = (1,0,0): column 0 at x = 1 - 2 + 0.25.
  CHECK(r00.origin[0] == doctest::Approx(1 - 2 + 0.25));
  CHECK(r00.origin[1] == doctest::Approx(2 + 1 - 0.25));
  CHECK(r00.origin[2] == doctest::Approx(3));
  CHECK(cam.half_h() == doctest::Approx(1.0));
}

TEST_CASE("Camera: world_to_clip maps points on every pixel's ray back to that pixel") {
  const std::vector<Camera> cams = {
      Camera::perspective({3, -2, 1.5}, {0.2, 0.1, -0.3}, {0, 0, 1}, 35.0),
      Camera::perspective({0, 0, 0}, {1, 1, 1}, {0, 1, 0}, 120.0),
      Camera::orthographic({0.5, 0.5, 0.5}, {-1, -0.8, -0.6}, {0, 0, 1}, 2.0, 1.2),
  };
  for (const auto& c : cams) {
    const CameraFrame cam(c, 13, 7);
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 13; ++i) {
        const auto ray = cam.ray(i + 0.5, j + 0.5);
        for (double t : {0.5, 1.0, 3.0}) {
          const Vec3 p = ray.origin + t * ray.dir;
          const auto px =
              project(cam, p, c.projection == render::Projection::Perspective ? 0.1 : -5.0, 10.0);
          CHECK(px[0] == doctest::Approx(i + 0.5).epsilon(1e-9));
          CHECK(px[1] == doctest::Approx(j + 0.5).epsilon(1e-9));
          CHECK(px[2] >= 0.0);
          CHECK(px[2] <= 1.0);
        }
      }
  }
}

TEST_CASE("Camera: the default view frames the whole domain") {
  const Vec3 lo{-1, 0, 2}, hi{3, 1, 10};
  for (const auto& size : {std::array<int, 2>{512, 512}, {800, 300}, {200, 900}}) {
    const Camera c = Camera::default_view(lo, hi, size[0], size[1]);
    const CameraFrame cam(c, size[0], size[1]);
    CHECK(c.fov_y_deg == 30.0);
    CHECK(c.center == 0.5 * (lo + hi));
    const Vec3 d = glm::normalize(c.eye - c.center);
    CHECK(d[0] == doctest::Approx(1 / std::sqrt(2.0)));
    for (int k = 0; k < 8; ++k) {
      const Vec3 p{(k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]};
      const auto px = project(cam, p, 0.01, 1000.0);
      CHECK(px[0] >= 0.0);
      CHECK(px[0] <= size[0]);
      CHECK(px[1] >= 0.0);
      CHECK(px[1] <= size[1]);
    }
  }
}

TEST_CASE("Camera: degenerate cameras are DataErrors") {
  CHECK_THROWS_AS(Camera::perspective({1, 1, 1}, {1, 1, 1}, {0, 0, 1}, 30).validate(), DataError);
  CHECK_THROWS_AS(Camera::perspective({0, 0, 0}, {0, 0, 1}, {0, 0, 1}, 30).validate(), DataError);
  CHECK_THROWS_AS(Camera::perspective({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 180).validate(), DataError);
  CHECK_THROWS_AS(Camera::orthographic({0, 0, 0}, {0, 0, 0}, {0, 0, 1}, 1).validate(), DataError);
  CHECK_THROWS_AS(Camera::orthographic({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, -1).validate(), DataError);
  CHECK_THROWS_AS(CameraFrame(Camera::perspective({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 30), 0, 5),
                  DataError);
  try {
    Camera::perspective({0, 0, 0}, {0, 0, 5}, {0, 0, 2}, 30).validate("--eye");
    FAIL("no throw");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).find("parallel") != std::string::npos);
    CHECK(std::string(e.what()).find("--eye") == 0);
  }
}

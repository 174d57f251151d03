// The grid overlay (engine/render/grid_overlay.hpp) against geometry: an orthographic view of one
// box has an analytic square outline; for perspective views every pixel written lies near an edge
// projected with the GPU matrices (CameraFrame::world_to_clip, independent of the overlay's own
// projection), and every edge's interior is covered.
#include "render/grid_overlay.hpp"

#include "io/dataset.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using namespace amrvr;
using render::Camera;
using render::Vec3;

namespace {

amr::Hierarchy one_box() {
  amr::Hierarchy h;
  h.name = "one box";
  h.fields = {"density"};
  amr::Level l;
  l.domain = amr::Box{{0, 0, 0}, {7, 7, 7}};
  l.grids.push_back(amr::Grid{l.domain, {}});
  h.levels.push_back(l);
  return h;
}

render::ResolvedFrame frame_for(const Camera& c, int w, int h, int max_level) {
  render::ResolvedFrame f;
  f.desc.camera = c;
  f.desc.width = w;
  f.desc.height = h;
  f.max_level = max_level;
  return f;
}

std::array<double, 2> project(const render::CameraFrame& cam, const Vec3& p) {
  const auto m = cam.world_to_clip(1e-3, 100.0);
  const auto c = m * glm::dvec4(p, 1.0);
  return {(c[0] / c[3] + 1) / 2 * cam.width_px(), (c[1] / c[3] + 1) / 2 * cam.height_px()};
}

double distance_to_segment(double px, double py, std::array<double, 2> a, std::array<double, 2> b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((px - a[0]) * dx + (py - a[1]) * dy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - (a[0] + t * dx), py - (a[1] + t * dy));
}

} // namespace

TEST_CASE("grid overlay: an orthographic box is an exact square outline, blended over the image") {
  const amr::Hierarchy h = one_box();
  const int n = 64;
  // Width 2 centred on the box: the unit box spans pixels 16..48.
  const auto f =
      frame_for(Camera::orthographic({0.5, 0.5, 0.5}, {0, 0, -1}, {0, 1, 0}, 2.0), n, n, 0);
  render::Image img{n, n, std::vector<double>(static_cast<std::size_t>(n * n * 4), 0.0)};
  for (std::size_t k = 0; k < img.rgba.size(); k += 4) {
    img.rgba[k] = 0.1;
    img.rgba[k + 3] = 0.25;
  }
  const auto before = img.rgba;
  const std::size_t written = render::draw_grid_overlay(img, h, f);
  CHECK(written > 0);
  const auto c = render::grid_overlay_color(0);
  // Interior outline pixels are crossed by two edges (z = lo and z = hi project onto each other).
  double r2 = 0.1, a2 = 0.25;
  for (int k = 0; k < 2; ++k) {
    r2 = c[0] * c[3] + (1 - c[3]) * r2;
    a2 = c[3] + (1 - c[3]) * a2;
  }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const bool on_x = (i == 16 || i == 48) && j >= 16 && j <= 48;
      const bool on_y = (j == 16 || j == 48) && i >= 16 && i <= 48;
      const double* p = img.pixel(i, j);
      const double* q = before.data() + (static_cast<std::size_t>(j) * n + i) * 4;
      INFO("pixel " << i << "," << j);
      if (!on_x && !on_y) {
        CHECK(p[0] == q[0]);
        CHECK(p[3] == q[3]);
      } else if (!(on_x && on_y)) { // an outline pixel that is not a corner
        CHECK(p[0] == doctest::Approx(r2));
        CHECK(p[3] == doctest::Approx(a2));
      } else {
        CHECK(p[3] > q[3]); // corners: several edges
      }
    }
}

TEST_CASE("grid overlay: perspective views write only next to projected edges and cover them") {
  const amr::Hierarchy h = io::open_dataset("preset:small");
  const int w = 96, hh = 72;
  for (const int max_level : {0, 2}) {
    const Camera cam = Camera::perspective({2.2, -1.4, 1.7}, {0.5, 0.5, 0.5}, {0, 0, 1}, 35.0);
    const auto f = frame_for(cam, w, hh, max_level);
    render::Image img{w, hh, std::vector<double>(static_cast<std::size_t>(w * hh * 4), 0.0)};
    render::draw_grid_overlay(img, h, f);
    const render::CameraFrame cf(cam, w, hh);
    std::vector<std::array<std::array<double, 2>, 2>> segs;
    for (int l = 0; l <= max_level; ++l)
      for (const auto& g : h.levels[static_cast<std::size_t>(l)].grids) {
        const auto [lo, hi] = h.world_bounds(l, g.box);
        for (int k = 0; k < 8; ++k)
          for (int bit = 1; bit < 8; bit <<= 1)
            if ((k & bit) == 0) {
              const auto corner = [&](int m) {
                return Vec3{(m & 1) ? hi[0] : lo[0], (m & 2) ? hi[1] : lo[1],
                            (m & 4) ? hi[2] : lo[2]};
              };
              segs.push_back({project(cf, corner(k)), project(cf, corner(k | bit))});
            }
      }
    int stray = 0;
    for (int j = 0; j < hh; ++j)
      for (int i = 0; i < w; ++i) {
        if (img.pixel(i, j)[3] == 0.0) continue;
        double d = 1e9;
        for (const auto& s : segs)
          d = std::min(d, distance_to_segment(i + 0.5, j + 0.5, s[0], s[1]));
        if (d > 1.0) ++stray; // a written pixel's centre is within a pixel of some edge
      }
    CHECK(stray == 0);
    int missed = 0;
    for (const auto& s : segs)
      for (double t = 0.05; t < 0.951; t += 0.05) {
        const double x = s[0][0] + t * (s[1][0] - s[0][0]), y = s[0][1] + t * (s[1][1] - s[0][1]);
        const int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
        if (i < 1 || j < 1 || i >= w - 1 || j >= hh - 1) continue;
        bool near = false;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
            near = near || img.pixel(i + di, j + dj)[3] > 0.0;
        missed += near ? 0 : 1;
      }
    CHECK(missed == 0);
  }
}

TEST_CASE("grid overlay: an eye inside the domain clips edges behind it") {
  const amr::Hierarchy h = io::open_dataset("preset:small");
  const Camera cam = Camera::perspective({0.5, 0.5, 0.5}, {1.0, 0.6, 0.5}, {0, 0, 1}, 60.0);
  const auto f = frame_for(cam, 64, 48, 2);
  render::Image img{64, 48, std::vector<double>(64 * 48 * 4, 0.0)};
  const std::size_t written = render::draw_grid_overlay(img, h, f);
  CHECK(written > 0);
  for (const double v : img.rgba)
    CHECK(std::isfinite(v));
}

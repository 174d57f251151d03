#include "render/grid_overlay.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>

namespace amrvr::render {

namespace {

// Eye-space point: x along right, y along true up (world units for ortho, tan for perspective
// after division), z the depth along forward.
struct EyePoint {
  double x, y, z;
};

} // namespace

std::array<double, 4> grid_overlay_color(int level) {
  static constexpr std::array<std::array<double, 4>, 8> palette = {{
      {1.0, 1.0, 1.0, 0.55}, // level 0: white
      {1.0, 0.85, 0.1, 0.6}, // 1: yellow
      {0.2, 1.0, 0.3, 0.6},  // 2: green
      {0.2, 0.7, 1.0, 0.65}, // 3: blue
      {1.0, 0.3, 0.3, 0.65}, // 4: red
      {1.0, 0.4, 1.0, 0.65}, // 5: magenta
      {0.3, 1.0, 1.0, 0.65}, // 6: cyan
      {1.0, 0.6, 0.2, 0.65}, // 7: orange
  }};
  return palette[static_cast<std::size_t>(level < 0 ? 0 : level) % palette.size()];
}

std::size_t draw_grid_overlay(Image& img, const amr::Hierarchy& h, const ResolvedFrame& f) {
  if (img.width <= 0 || img.height <= 0) return 0;
  AMRVR_ASSERT(f.desc.camera.has_value());
  const CameraFrame cam(*f.desc.camera, img.width, img.height);
  const bool persp = f.desc.camera->projection == Projection::Perspective;
  const double diag = glm::length(h.prob_hi - h.prob_lo);
  const double z_near = persp ? 1e-6 * (diag > 0 ? diag : 1.0) : -1e300;
  const double W = img.width, H = img.height;
  std::size_t written = 0;

  const auto to_eye = [&](const Vec3& p) {
    const Vec3 v = p - cam.origin();
    return EyePoint{glm::dot(v, cam.right()), glm::dot(v, cam.true_up()),
                    glm::dot(v, cam.forward())};
  };
  // Continuous pixel coordinates of an eye point in front of the near plane.
  const auto to_pixel = [&](const EyePoint& e, double& px, double& py) {
    double x = e.x / cam.half_w(), y = e.y / cam.half_h();
    if (persp) {
      x /= e.z;
      y /= e.z;
    }
    px = (x + 1.0) * 0.5 * W;
    py = (1.0 - y) * 0.5 * H;
  };
  const auto blend = [&](int i, int j, const std::array<double, 4>& c) {
    double* p =
        img.rgba.data() + (static_cast<std::size_t>(j) * static_cast<std::size_t>(img.width) +
                           static_cast<std::size_t>(i)) *
                              4;
    const double a = c[3];
    for (int k = 0; k < 3; ++k)
      p[k] = c[static_cast<std::size_t>(k)] * a + (1.0 - a) * p[k];
    p[3] = a + (1.0 - a) * p[3];
    ++written;
  };
  const auto segment = [&](EyePoint a, EyePoint b, const std::array<double, 4>& c) {
    if (persp) {
      if (a.z < z_near && b.z < z_near) return;
      // Clip at the near plane.
      if (a.z < z_near || b.z < z_near) {
        const double t = (z_near - a.z) / (b.z - a.z);
        const EyePoint m{a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), z_near};
        (a.z < z_near ? a : b) = m;
      }
    }
    double x0, y0, x1, y1;
    to_pixel(a, x0, y0);
    to_pixel(b, x1, y1);
    // Liang–Barsky against a margin around the image, so DDA loops stay bounded.
    double t0 = 0.0, t1 = 1.0;
    const double dx = x1 - x0, dy = y1 - y0;
    const double p[4] = {-dx, dx, -dy, dy};
    const double q[4] = {x0 + 1.0, W + 1.0 - x0, y0 + 1.0, H + 1.0 - y0};
    for (int k = 0; k < 4; ++k) {
      if (p[k] == 0.0) {
        if (q[k] < 0.0) return;
        continue;
      }
      const double r = q[k] / p[k];
      if (p[k] < 0.0)
        t0 = std::max(t0, r);
      else
        t1 = std::min(t1, r);
      if (t0 > t1) return;
    }
    const double sx = x0 + t0 * dx, sy = y0 + t0 * dy, ex = x0 + t1 * dx, ey = y0 + t1 * dy;
    const int steps = static_cast<int>(std::ceil(std::max(std::abs(ex - sx), std::abs(ey - sy))));
    int last_i = -1, last_j = -1;
    for (int s = 0; s <= steps; ++s) {
      const double t = steps == 0 ? 0.0 : static_cast<double>(s) / steps;
      const int i = static_cast<int>(std::floor(sx + t * (ex - sx)));
      const int j = static_cast<int>(std::floor(sy + t * (ey - sy)));
      if (i == last_i && j == last_j) continue;
      last_i = i;
      last_j = j;
      if (i >= 0 && j >= 0 && i < img.width && j < img.height) blend(i, j, c);
    }
  };

  for (int l = 0; l <= f.max_level && l < h.num_levels(); ++l) {
    const auto color = grid_overlay_color(l);
    for (const auto& g : h.levels[static_cast<std::size_t>(l)].grids) {
      const auto [lo, hi] = h.world_bounds(l, g.box);
      EyePoint c[8];
      for (int k = 0; k < 8; ++k)
        c[k] = to_eye({(k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]});
      // The 12 edges: corner pairs differing in exactly one bit.
      for (int k = 0; k < 8; ++k)
        for (int bit = 1; bit < 8; bit <<= 1)
          if ((k & bit) == 0) segment(c[k], c[k | bit], color);
    }
  }
  return written;
}

} // namespace amrvr::render

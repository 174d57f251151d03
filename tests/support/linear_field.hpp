#pragma once
// Continuity oracles (issue 17): a linear field on any hierarchy, and raw emission images checked
// against its analytic line integral, for the CPU renderer's and the slicer's tests alike.
#include "amr/hierarchy.hpp"
#include "amr/memory_source.hpp"
#include "amr/validate.hpp"
#include "render/camera.hpp"
#include "render/frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace amrvr::test {

// The field: it varies across the view along z, not along it.
inline double linear_xy(const amr::Vec3d& p) {
  return 1.0 + 0.5 * p[0] + 0.25 * p[1];
}

// `h` with the field linear_xy in every cell (cell centres; for a linear field that is also each
// coarse cell's average of the fine cells it covers, what a file holds).
inline void set_linear_xy(amr::Hierarchy& h) {
  amr::fill_from_function(h, [](int, const amr::Vec3d& c) { return linear_xy(c); });
}

// Three levels split along a face: level 1 holds two grids that meet at x = 16 and a third that
// touches only their corner, level 2 one grid over the first two (ratios 2 and 4).
inline amr::Hierarchy split_hierarchy() {
  amr::Hierarchy h;
  h.name = "test:split";
  h.fields = {"density"};
  h.prob_lo = {0.0, 0.0, 0.0};
  h.prob_hi = {1.0, 1.0, 1.0};
  amr::Level l0, l1, l2;
  l0.domain = {{0, 0, 0}, {15, 15, 15}};
  l0.ratio_to_next = 2;
  l0.grids = {{{{0, 0, 0}, {7, 15, 15}}, {}}, {{{8, 0, 0}, {15, 15, 15}}, {}}};
  l1.domain = l0.domain.refine(2);
  l1.ratio_to_next = 4;
  l1.grids = {{{{6, 6, 6}, {15, 21, 21}}, {}},
              {{{16, 6, 6}, {25, 21, 21}}, {}},
              {{{26, 22, 22}, {29, 25, 25}}, {}}};
  l2.domain = l1.domain.refine(4);
  l2.grids = {{{{40, 40, 40}, {79, 71, 71}}, {}}};
  h.levels = {l0, l1, l2};
  amr::validate(h);
  return h;
}

struct EmissionCheck {
  double max_rel = 0.0; // over the pixels checked
  int checked = 0;      // pixels whose ray stays `margin` inside the x and y faces
  int over = 0;         // of those, beyond the tolerance
};

// Raw emission (R = ∫ f ds) against the analytic integral of linear_xy: along a ray the field is
// linear, so the integral is the mean of its ends times the path length. Only rays whose entry
// and exit lie at least `margin` inside the domain's x and y faces are checked (the domain is a
// box, so the whole path then does): within a cell of those faces the field is clamped to the
// edge. linear_xy does not vary along z, where the clamp changes nothing.
inline EmissionCheck check_linear_emission(const amr::Hierarchy& h, const render::Camera& camera,
                                           const render::Image& img, double margin,
                                           double tolerance) {
  const render::CameraFrame cam(camera, img.width, img.height);
  EmissionCheck e;
  for (int j = 0; j < img.height; ++j)
    for (int i = 0; i < img.width; ++i) {
      const render::Ray r = cam.ray(i + 0.5, j + 0.5);
      double t0 = r.t_min, t1 = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int a = 0; a < 3; ++a) {
        if (r.dir[a] == 0.0) {
          miss = miss || r.origin[a] < h.prob_lo[a] || r.origin[a] > h.prob_hi[a];
          continue;
        }
        const double u = (h.prob_lo[a] - r.origin[a]) / r.dir[a];
        const double v = (h.prob_hi[a] - r.origin[a]) / r.dir[a];
        t0 = std::max(t0, std::min(u, v));
        t1 = std::min(t1, std::max(u, v));
      }
      if (miss || !(t1 > t0)) continue;
      const amr::Vec3d p0 = r.origin + t0 * r.dir, p1 = r.origin + t1 * r.dir;
      bool inside = true;
      for (int a = 0; a < 2; ++a)
        for (const amr::Vec3d& p : {p0, p1})
          inside = inside && p[a] >= h.prob_lo[a] + margin && p[a] <= h.prob_hi[a] - margin;
      if (!inside) continue;
      const double want = 0.5 * (linear_xy(p0) + linear_xy(p1)) * (t1 - t0);
      const double rel = std::abs(img.pixel(i, j)[0] - want) / want;
      e.max_rel = std::max(e.max_rel, rel);
      ++e.checked;
      if (!(rel <= tolerance)) ++e.over;
    }
  return e;
}

struct ContinuityView {
  std::string name;
  render::Camera camera;
};

// Along z, and two oblique views (orthographic and perspective) whose central rays enter and
// leave through the z faces.
inline std::vector<ContinuityView> continuity_views(const amr::Hierarchy& h) {
  const amr::Vec3d c = 0.5 * (h.prob_lo + h.prob_hi);
  const amr::Vec3d ext = h.prob_hi - h.prob_lo;
  const double w = std::max(ext[0], ext[1]);
  return {
      {"orthographic along +z", render::Camera::orthographic(c, {0, 0, 1}, {0, 1, 0}, 1.1 * w)},
      {"orthographic oblique",
       render::Camera::orthographic(c, {0.13 * ext[0] / ext[2], -0.09 * ext[1] / ext[2], 1.0},
                                    {0, 1, 0}, 1.1 * w)},
      {"perspective oblique",
       render::Camera::perspective(c + amr::Vec3d{0.07 * ext[0], 0.05 * ext[1], -3.0 * ext[2]},
                                   c + amr::Vec3d{-0.03 * ext[0], 0.02 * ext[1], 0.0}, {0, 1, 0},
                                   12.0)},
  };
}

} // namespace amrvr::test

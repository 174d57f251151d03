#include "gen/presets.hpp"

#include "amr/memory_source.hpp"
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "gen/fields.hpp"
#include "gen/regrid.hpp"
#include "gen/rng.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace amrvr::gen {
namespace {

using amr::Vec3d;

double dist2(const Vec3d& a, const Vec3d& b) {
  const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return x * x + y * y + z * z;
}

amr::Hierarchy finish(amr::Hierarchy h, const std::string& name, std::vector<std::string> fields,
                      const amr::CellFunction& f) {
  h.name = "preset:" + name;
  h.fields = std::move(fields);
  amr::fill_from_function(h, f);
  amr::validate(h);
  return h;
}

// A few Gaussian blobs; refined where the density is high (a gradient criterion would leave
// each blob's flat top unflagged and cut it into a hollow shell of many small boxes).
amr::Hierarchy make_small(std::uint64_t seed) {
  Rng rng(seed);
  struct Blob {
    Vec3d c;
    double amp, sigma;
  };
  std::vector<Blob> blobs;
  for (int i = 0; i < 3; ++i)
    blobs.push_back({{rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.7)},
                     rng.uniform(1.5, 3.0),
                     rng.uniform(0.07, 0.1)});
  auto density = [blobs](const Vec3d& p) {
    double v = 1.0;
    for (const Blob& b : blobs)
      v += b.amp * std::exp(-dist2(p, b.c) / (b.sigma * b.sigma));
    return v;
  };
  RegridOptions o;
  o.base_cells = {16, 16, 16};
  o.ratios = {2, 2};
  o.max_grid_size = {8, 16, 16};
  o.blocking_factor = 4;
  auto h = build_hierarchy(o, [&](int level, const LevelGeometry& g, const amr::Box& region) {
    return tag_by_value(density, level == 0 ? 1.25 : 1.6, g, region);
  });
  return finish(std::move(h), "small", {"density"},
                [&](int, const Vec3d& p) { return density(p); });
}

amr::Hierarchy bubble_of(const ShockBubble& s, int coarsen) {
  RegridOptions o;
  o.base_cells = {32 / coarsen, 32 / coarsen, 80 / coarsen};
  o.prob_hi = {1.0, 1.0, 2.5};
  o.ratios = {2, 4};
  o.max_grid_size = {32 / coarsen, 32 / coarsen, 24 / std::min(coarsen, 2)};
  o.blocking_factor = 8 / std::min(coarsen, 2);
  o.n_error_buf = 2;
  auto density = [&s](const Vec3d& p) { return s.density(p); };
  auto h = build_hierarchy(o, [&](int, const LevelGeometry& g, const amr::Box& region) {
    return tag_by_gradient(density, 0.1, g, region);
  });
  return finish(std::move(h), "bubble", {"density", "vorticity"},
                [&s](int c, const Vec3d& p) { return c == 0 ? s.density(p) : s.vorticity(p); });
}

amr::Hierarchy make_bubble(std::uint64_t seed) {
  return bubble_of(ShockBubble::from_seed(seed), 1);
}

// One point-like peak rho = 1 / (r^2 + eps^2), refined where rho > 16 * 4^level: the tagged
// ball then has a radius of about 2 cells on every level, so each level is one small box.
amr::Hierarchy make_deep(std::uint64_t seed) {
  Rng rng(seed);
  const Vec3d c{rng.uniform(0.4, 0.6), rng.uniform(0.4, 0.6), rng.uniform(0.4, 0.6)};
  auto density = [c](const Vec3d& p) { return 1.0 / (dist2(p, c) + 1e-14); };
  RegridOptions o;
  o.base_cells = {8, 8, 8};
  o.ratios.assign(15, 2);
  o.max_grid_size = {16};
  o.blocking_factor = 4;
  o.efficiency = 0.4; // a digital ball fills ~0.5 of its box: keep it one box, not a mosaic
  auto h = build_hierarchy(o, [&](int level, const LevelGeometry& g, const amr::Box& region) {
    return tag_by_value(density, 16.0 * std::ldexp(1.0, 2 * level), g, region);
  });
  return finish(std::move(h), "deep", {"density"}, [&](int, const Vec3d& p) { return density(p); });
}

// The refined region follows a hidden pair of balls, but every cell holds constant_value.
amr::Hierarchy make_constant(std::uint64_t seed) {
  Rng rng(seed);
  const Vec3d c0{rng.uniform(0.3, 0.45), rng.uniform(0.3, 0.45), rng.uniform(0.3, 0.45)};
  const Vec3d c1{rng.uniform(0.6, 0.7), rng.uniform(0.6, 0.7), rng.uniform(0.6, 0.7)};
  const double r0 = rng.uniform(0.11, 0.13), r1 = rng.uniform(0.07, 0.09);
  auto shape = [=](const Vec3d& p) {
    return std::max(r0 - std::sqrt(dist2(p, c0)), r1 - std::sqrt(dist2(p, c1)));
  };
  RegridOptions o;
  o.base_cells = {16, 16, 16};
  o.ratios = {2, 4, 2};
  o.max_grid_size = {8, 16, 32, 64};
  o.blocking_factor = 8;
  o.efficiency = 0.45;
  o.min_width = 4;
  auto h = build_hierarchy(o, [&](int, const LevelGeometry& g, const amr::Box& region) {
    return tag_by_value(shape, 0.0, g, region);
  });
  return finish(std::move(h), "constant", {"density"},
                [](int, const Vec3d&) { return constant_value; });
}

} // namespace

amr::Hierarchy make_cluster(std::uint64_t seed, int num_levels, int base_cells) {
  AMRVR_ASSERT(num_levels >= 2 && base_cells >= 8);
  // Mass-based refinement as cosmology codes use it: refine where rho * dx^3 exceeds a fixed
  // mass, i.e. rho > threshold * 8^level. A peak of amplitude threshold * 8^depth and core
  // radius K / (base * 2^depth) then tags a ball of about K cells radius on every level up to
  // `depth`: deep, nested refinement with a similar cell count per level.
  const double threshold = 4.0;
  Rng rng(seed);
  PeakSet set;
  set.background = 1.0;
  const int deepest = num_levels;
  for (int i = 0; i < 5; ++i) {
    const bool is_main = i == 0; // the one peak that drives refinement to the finest level
    const double depth = is_main ? deepest + 0.5 : rng.uniform(0.55, 0.9) * deepest;
    // Tagged radius in cells, scaled with the base so a smaller base keeps the same shapes.
    const double k_cells = (is_main ? 36.0 : rng.uniform(16.0, 30.0)) * base_cells / 64.0;
    const Vec3d c =
        is_main ? Vec3d{rng.uniform(0.4, 0.6), rng.uniform(0.4, 0.6), rng.uniform(0.4, 0.6)}
                : Vec3d{rng.uniform(0.15, 0.85), rng.uniform(0.15, 0.85), rng.uniform(0.15, 0.85)};
    set.peaks.push_back(
        {c, threshold * std::pow(8.0, depth), k_cells / (base_cells * std::pow(2.0, depth))});
  }
  RegridOptions o;
  o.base_cells = {base_cells, base_cells, base_cells};
  o.ratios.assign(static_cast<std::size_t>(num_levels - 1), 2);
  o.max_grid_size = {16};
  o.blocking_factor = 4;
  o.efficiency = 0.8;
  auto density = [&set](const Vec3d& p) { return set.density(p); };
  auto h = build_hierarchy(o, [&](int level, const LevelGeometry& g, const amr::Box& region) {
    return tag_by_value(density, threshold * std::ldexp(1.0, 3 * level), g, region);
  });
  return finish(std::move(h), "cluster", {"density"},
                [&](int, const Vec3d& p) { return set.density(p); });
}

amr::Hierarchy make_bubble_step(std::uint64_t seed, int step, int num_steps, int coarsen) {
  AMRVR_ASSERT(num_steps >= 1 && step >= 0 && step < num_steps);
  if (coarsen != 1 && coarsen != 2 && coarsen != 4)
    throw DataError("bubble series: coarsen: expected 1, 2 or 4, got " + std::to_string(coarsen));
  ShockBubble s = ShockBubble::from_seed(seed);
  // The shocked ring is carried downstream (+z) and widens as it rolls up; the shock runs ahead
  // of it. Both move by several finest cells a step, so the refined region follows them.
  const double u = num_steps == 1 ? 0.0 : static_cast<double>(step) / (num_steps - 1);
  s.ring_center[2] += 0.5 * u;
  s.ring_radius *= 1.0 + 0.2 * u;
  s.z_shock += 0.45 * u;
  amr::Hierarchy h = bubble_of(s, coarsen);
  h.time = bubble_step_time * step;
  return h;
}

std::vector<std::string> preset_names() {
  return {"small", "bubble", "cluster", "deep", "constant"};
}

amr::Hierarchy make_preset(const std::string& name, std::uint64_t seed) {
  if (name == "small") return make_small(seed);
  if (name == "bubble") return make_bubble(seed);
  if (name == "cluster") return make_cluster(seed, 10, 64);
  if (name == "deep") return make_deep(seed);
  if (name == "constant") return make_constant(seed);
  std::string valid;
  for (const auto& n : preset_names())
    valid += (valid.empty() ? "" : ", ") + n;
  throw DataError("unknown preset '" + name + "' (valid presets: " + valid + ")");
}

} // namespace amrvr::gen

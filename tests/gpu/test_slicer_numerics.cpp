// The Vulkan slicer's numerics (issues 4 and 7): split grids draw the unsplit image; the
// `constant` preset against the analytic opacity 1 - exp(-σL); many patches against one grid of
// the same constant; a domain far from the origin against the same one at the origin; the
// classic-segment option; the explicit patch-order overload and the fragment counter.
#include "gpu_fixture.hpp"

#include "amr/memory_source.hpp"
#include "core/error.hpp"
#include "gen/presets.hpp"
#include "render/camera.hpp"
#include "render/frame.hpp"
#include "spatial/kd_tree.hpp"
#include "vk/slice_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;
namespace render = amrvr::render;
namespace amr = amrvr::amr;

namespace {

double max_abs_diff(const render::Image& a, const render::Image& b) {
  REQUIRE(a.rgba.size() == b.rgba.size());
  double m = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
    m = std::max(m, std::abs(a.rgba[i] - b.rgba[i]));
  return m;
}

// `whole_patches`: one patch per grid (no cost-balancing halving).
render::Image slice(avk::Context& ctx, const amr::Hierarchy& h, const render::FrameDescription& fd,
                    avk::SliceRendererOptions o, avk::SliceRenderStats* stats = nullptr,
                    bool whole_patches = false) {
  const auto rf = render::resolve(fd, h);
  amrvr::spatial::KdTreeOptions topt;
  if (whole_patches) topt.max_patch_cost_fraction = 0.0;
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level, topt);
  avk::SliceRenderer gpu(ctx, h, o);
  return gpu.render(tree, rf, stats);
}

amr::Vec3d centre_of(const amr::Hierarchy& h) {
  return {(h.prob_lo[0] + h.prob_hi[0]) / 2, (h.prob_lo[1] + h.prob_hi[1]) / 2,
          (h.prob_lo[2] + h.prob_hi[2]) / 2};
}

// The constant field as ONE level-0 grid over the constant preset's domain, with the cells of
// `like`'s level `resolution_of`.
amr::Hierarchy one_grid_like(const amr::Hierarchy& like, int resolution_of = 0) {
  amr::Hierarchy h;
  h.name = "one grid";
  h.fields = like.fields;
  h.prob_lo = like.prob_lo;
  h.prob_hi = like.prob_hi;
  amr::Level level;
  level.domain = like.levels[static_cast<std::size_t>(resolution_of)].domain;
  level.grids.push_back({level.domain, {}});
  h.levels.push_back(level);
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return amrvr::gen::constant_value; });
  return h;
}

// Slab test of a ray against a box: [t0, t1] (t0 > t1: missed).
std::pair<double, double> clip_ray(const render::Ray& r, const amr::Vec3d& lo,
                                   const amr::Vec3d& hi) {
  double t0 = r.t_min, t1 = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < 3; ++a) {
    if (r.dir[a] == 0.0) {
      if (r.origin[a] < lo[a] || r.origin[a] > hi[a]) return {1.0, 0.0};
      continue;
    }
    const double u = (lo[a] - r.origin[a]) / r.dir[a], v = (hi[a] - r.origin[a]) / r.dir[a];
    t0 = std::max(t0, std::min(u, v));
    t1 = std::min(t1, std::max(u, v));
  }
  return {t0, t1};
}

// True when some patch crossing of the pixel's ray (positive length) holds no plane of its level
// (counted with a margin, so a plane within rounding of a crossing end counts as missing). Such
// a crossing is drawn as one midpoint sample on the patch's exit face (slice.frag); before that
// it was dropped and these pixels lost its length. It happens near patch edges and corners. The
// tests below check every pixel and count these to show that the case is exercised.
bool has_planeless_crossing(const amr::Hierarchy& h, const amrvr::spatial::KdTree& tree,
                            const render::SlicePlanes& planes, const render::Ray& r) {
  for (const auto& p : tree.patches()) {
    const auto [lo, hi] = h.world_bounds(p.grid.level, p.box);
    double t0 = r.t_min, t1 = std::numeric_limits<double>::infinity();
    bool miss = false;
    for (std::size_t a = 0; a < 3 && !miss; ++a) {
      if (r.dir[a] == 0.0) {
        miss = r.origin[a] < lo[a] || r.origin[a] >= hi[a];
        continue;
      }
      const double u = (lo[a] - r.origin[a]) / r.dir[a], v = (hi[a] - r.origin[a]) / r.dir[a];
      t0 = std::max(t0, std::min(u, v));
      t1 = std::min(t1, std::max(u, v));
    }
    if (miss || !(t1 > t0)) continue;
    const double delta = planes.spacing[static_cast<std::size_t>(p.grid.level)];
    const auto d = [&](double t) {
      return glm::dot(r.origin + t * r.dir - planes.reference_point, planes.normal) / delta;
    };
    const double eps = 1e-4;
    if (std::ceil(d(t0) + eps) > std::floor(d(t1) - eps)) return true;
  }
  return false;
}

struct AnalyticError {
  double max_err = 0.0;
  int checked = 0, hits = 0, planeless = 0;
};

// Per-pixel opacity of the slicer against 1 - exp(-σL), L the ray's path in the domain, on the
// every pixel (`planeless` counts those with a plane-less crossing).
// `remedy`: SliceRendererOptions::float16_remedy (off: the target exactly as asked).
AnalyticError constant_vs_analytic(avk::Context& ctx, const amr::Hierarchy& h,
                                   const render::FrameDescription& fd, avk::TargetFormat target,
                                   bool remedy = false, avk::SliceRenderStats* stats = nullptr) {
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx, h, {.target = target, .float16_remedy = remedy});
  const render::Image img = gpu.render(tree, rf, stats);
  const double alpha = rf.desc.tf->lookup(amrvr::gen::constant_value)[3];
  REQUIRE(alpha > 0.0);
  const double sigma = -std::log1p(-alpha) / rf.desc.reference_length;
  const render::CameraFrame cam(*rf.desc.camera, fd.width, fd.height);
  const auto planes = render::slice_planes(h, cam, rf.desc.samples_per_cell);
  AnalyticError e;
  for (int j = 0; j < fd.height; ++j)
    for (int i = 0; i < fd.width; ++i) {
      const render::Ray r = cam.ray(i + 0.5, j + 0.5);
      if (has_planeless_crossing(h, tree, planes, r)) ++e.planeless;
      const auto [t0, t1] = clip_ray(r, h.prob_lo, h.prob_hi);
      const double len = std::max(0.0, t1 - t0);
      const double expected = -std::expm1(-sigma * len);
      e.max_err = std::max(e.max_err, std::abs(img.pixel(i, j)[3] - expected));
      ++e.checked;
      if (expected > 0.05) ++e.hits;
    }
  return e;
}

render::FrameDescription frame(int w, int h) {
  render::FrameDescription fd;
  fd.width = w;
  fd.height = h;
  return fd;
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture,
                  "slicer: grids split into pieces draw the unsplit image (rgba32f, 1e-6)") {
  const auto h = amrvr::gen::make_preset("small");
  const auto c = centre_of(h);
  const double ext = h.prob_hi[0] - h.prob_lo[0];
  std::vector<std::pair<std::string, render::FrameDescription>> views;
  views.emplace_back("default", frame(64, 56));
  auto inside = frame(64, 64);
  inside.camera = render::Camera::perspective(
      {c[0] + 0.13 * ext, c[1] - 0.07 * ext, c[2] + 0.05 * ext},
      {c[0] - ext, c[1] + 0.3 * ext, c[2] - 0.2 * ext}, {0, 0, 1}, 70.0);
  views.emplace_back("eye inside", inside);
  auto ortho = frame(64, 64);
  ortho.camera = render::Camera::orthographic(c, {-1, -0.4, -0.7}, {0, 0, 1}, 1.6 * ext);
  views.emplace_back("ortho", ortho);
  for (const auto sampling : {render::Sampling::Nearest, render::Sampling::Linear}) {
    for (auto [name, fd] : views) {
      fd.sampling = sampling;
      CAPTURE(name);
      CAPTURE(render::to_string(sampling));
      avk::SliceRenderStats whole_stats, split_stats;
      const auto whole = slice(ctx(), h, fd, {.target = avk::TargetFormat::Rgba32f}, &whole_stats);
      // 7-texel images: interior pieces own 3 cells between overlaps of 2 (kSplitOverlap).
      const auto split = slice(
          ctx(), h, fd, {.target = avk::TargetFormat::Rgba32f, .max_image_dim = 7}, &split_stats);
      CHECK(whole_stats.pieces_drawn == whole_stats.patches_drawn);
      CHECK(split_stats.patches_drawn == whole_stats.patches_drawn);
      CHECK(split_stats.pieces_drawn > 2 * split_stats.patches_drawn); // really split
      double peak = 0.0;
      for (const double v : whole.rgba)
        peak = std::max(peak, v);
      CHECK(peak > 0.05);
      const double d = max_abs_diff(whole, split);
      MESSAGE(name << " " << std::string(render::to_string(sampling)) << ": "
                   << split_stats.pieces_drawn << " pieces of " << split_stats.patches_drawn
                   << " patches, max abs diff " << d);
      CHECK(d <= 1e-6);
    }
  }
}

TEST_CASE_FIXTURE(GpuFixture,
                  "slicer: draw groups of 1, 3 and the default draw the same image bit for bit") {
  // Grouping only changes how patches are submitted (descriptor arrays and one multi-draw per
  // group, each draw's firstInstance picking its image): the same fragments in the same order.
  // Group 3 leaves a partial last group; split grids put several pieces of one grid in a group.
  const auto h = amrvr::gen::make_preset("small");
  for (const std::uint32_t max_dim : {0U, 7U}) {
    for (const auto mode : {render::RenderMode::Dvr, render::RenderMode::Emission}) {
      for (const auto sampling : {render::Sampling::Nearest, render::Sampling::Linear}) {
        auto fd = frame(48, 40);
        fd.mode = mode;
        fd.sampling = sampling;
        CAPTURE(max_dim);
        CAPTURE(render::to_string(mode));
        CAPTURE(render::to_string(sampling));
        avk::SliceRenderStats s1, s3, sd;
        const auto one = slice(
            ctx(), h, fd,
            {.target = avk::TargetFormat::Rgba32f, .max_image_dim = max_dim, .draw_group = 1}, &s1);
        const auto three = slice(
            ctx(), h, fd,
            {.target = avk::TargetFormat::Rgba32f, .max_image_dim = max_dim, .draw_group = 3}, &s3);
        const auto dflt = slice(
            ctx(), h, fd, {.target = avk::TargetFormat::Rgba32f, .max_image_dim = max_dim}, &sd);
        REQUIRE(s1.pieces_drawn > 3);
        CHECK(s1.draw_groups == s1.pieces_drawn);
        // Devices without multiDrawIndirect or drawIndirectFirstInstance fall back to groups of 1.
        CHECK((s3.draw_groups == (s3.pieces_drawn + 2) / 3 || s3.draw_groups == s3.pieces_drawn));
        CHECK(sd.draw_groups <= s3.draw_groups);
        double peak = 0.0;
        for (const double v : one.rgba)
          peak = std::max(peak, v);
        CHECK(peak > 0.01);
        CHECK(max_abs_diff(one, three) == 0.0);
        CHECK(max_abs_diff(one, dflt) == 0.0);
      }
    }
  }
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: constant preset against the analytic opacity (rgba32f 1e-5, "
                              "rgba16f with the float16 remedy 2e-3, raw 1e-2, rgba8 misses)") {
  const auto h = amrvr::gen::make_preset("constant");
  REQUIRE(h.num_levels() == 4);
  const auto c = centre_of(h);
  const double ext = h.prob_hi[0] - h.prob_lo[0];
  std::vector<std::pair<std::string, render::FrameDescription>> views;
  views.emplace_back("perspective outside", frame(64, 64));
  auto inside = frame(64, 64);
  inside.camera = render::Camera::perspective(
      {c[0] + 0.11 * ext, c[1] - 0.06 * ext, c[2] + 0.04 * ext},
      {c[0] - ext, c[1] + 0.3 * ext, c[2] - 0.2 * ext}, {0, 0, 1}, 70.0);
  views.emplace_back("perspective, eye inside", inside);
  auto ortho = frame(64, 64);
  ortho.camera = render::Camera::orthographic(c, {-1, -0.6, -0.3}, {0, 0, 1}, 1.7 * ext);
  views.emplace_back("orthographic", ortho);
  auto ortho_in = frame(64, 64);
  ortho_in.camera = render::Camera::orthographic({c[0] + 0.1 * ext, c[1], c[2]}, {0.3, -1, 0.5},
                                                 {0, 0, 1}, 1.7 * ext);
  views.emplace_back("orthographic, view plane inside", ortho_in);
  for (auto [name, fd] : views) {
    // Opacity 0.05 per level-0 cell: a ray through the domain reaches 0.5 to 0.8.
    fd.tf = render::TransferFunction::preset("viridis", 0.0, 2.0, render::TfScale::Linear, 0.1);
    CAPTURE(name);
    const auto e16 = constant_vs_analytic(ctx(), h, fd, avk::TargetFormat::Rgba16f);
    avk::SliceRenderStats st;
    const auto e16_auto = constant_vs_analytic(ctx(), h, fd, avk::TargetFormat::Rgba16f, true, &st);
    const auto e32 = constant_vs_analytic(ctx(), h, fd, avk::TargetFormat::Rgba32f);
    const auto e8 = constant_vs_analytic(ctx(), h, fd, avk::TargetFormat::Rgba8);
    MESSAGE(name << ": " << e16.checked << " pixels checked (" << e16.hits
                 << " with opacity > 0.05), " << e16.planeless
                 << " with a plane-less crossing; max |alpha - (1 - exp(-sigma L))|: rgba32f "
                 << e32.max_err << ", rgba16f " << e16.max_err << " (with the remedy "
                 << e16_auto.max_err << ", predicted deficit " << st.float16_deficit
                 << ", drawn into " << std::string(avk::to_string(st.target)) << "), rgba8 "
                 << e8.max_err);
    CHECK(e16.hits > 300);
    CHECK(e16.planeless > 0); // the midpoint samples are exercised
    // The segments tile the path exactly (plane-less crossings by their midpoint sample): float32
    // blending meets the formula to ~1e-6 on every pixel.
    CHECK(e32.max_err < 1e-5);
    // Issue 4 asks 2e-3 of rgba16f; measured on lavapipe 5.5e-3 .. 6.6e-3 on these views: the
    // float16 target rounds every blend (half an ulp is 2.4e-4 at opacity 0.5, and a level-3
    // slice adds only ~3 ulps), over up to ~250 slices of the finest level. rgba32f with the
    // same slices is exact to 1e-6, so the error is the target's, not the segments'. Bounded
    // here so a regression shows; the gap to 2e-3 stands (reported, not hidden).
    CHECK(e16.max_err < 1e-2);
    // The default (float16_remedy): the engine predicts that rgba16f would miss 2e-3 on this frame
    // and draws it into rgba32f; then the bound holds. (Round-to-nearest float16 blending, which
    // Vulkan also allows, would need no remedy here: lavapipe rounds toward zero, see
    // docs/numerics.md.)
    CHECK(st.float16_checked);
    CHECK(st.float16_stagnates == (e16.max_err > 2e-3));
    CHECK(e16_auto.max_err < 2e-3);
    CHECK(e8.max_err > 2e-3); // rgba8 measurably misses the bound
    CHECK(e8.max_err > e16.max_err);
  }
}

namespace {

struct EmissionError {
  double max_rel = 0.0, p999_rel = 0.0; // over pixels whose path is at least a fifth of the longest
  avk::SliceRenderStats stats;
};

// Emission of the constant field against the analytic C × L per pixel (every channel): without a
// TF each sample adds v·s, so rgb = C·L and alpha = L; with one, (rgb·a, a)·s/ref.
EmissionError emission_vs_analytic(avk::Context& ctx, const amr::Hierarchy& h,
                                   const render::FrameDescription& fd, avk::TargetFormat target,
                                   bool remedy) {
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx, h, {.target = target, .float16_remedy = remedy});
  EmissionError e;
  const render::Image img = gpu.render(tree, rf, &e.stats);
  std::array<double, 4> per_length{1, 1, 1, 1};
  if (rf.desc.tf) {
    const auto t = rf.desc.tf->lookup(amrvr::gen::constant_value);
    per_length = {t[0] * t[3], t[1] * t[3], t[2] * t[3], t[3]};
    for (auto& c : per_length)
      c /= rf.desc.reference_length;
  } else {
    for (std::size_t c = 0; c < 3; ++c)
      per_length[c] = amrvr::gen::constant_value;
  }
  const render::CameraFrame cam(*rf.desc.camera, fd.width, fd.height);
  std::vector<std::pair<double, int>> paths;
  double longest = 0.0;
  for (int j = 0; j < fd.height; ++j)
    for (int i = 0; i < fd.width; ++i) {
      const auto [t0, t1] = clip_ray(cam.ray(i + 0.5, j + 0.5), h.prob_lo, h.prob_hi);
      paths.emplace_back(std::max(0.0, t1 - t0), j * fd.width + i);
      longest = std::max(longest, paths.back().first);
    }
  std::vector<double> rel;
  for (const auto& [len, k] : paths) {
    if (len < 0.2 * longest) continue;
    const auto i = k % fd.width, j = k / fd.width;
    for (std::size_t c = 0; c < 4; ++c) {
      if (!(per_length[c] > 0.0)) continue;
      const double expected = per_length[c] * len;
      rel.push_back(std::abs(img.pixel(i, j)[c] - expected) / expected);
    }
  }
  REQUIRE(rel.size() > 1000);
  std::sort(rel.begin(), rel.end());
  e.max_rel = rel.back();
  e.p999_rel = rel[static_cast<std::size_t>(0.999 * static_cast<double>(rel.size() - 1))];
  return e;
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture, "slicer: constant preset in emission mode against C x L: the default "
                              "target draws emission into rgba32f and meets 2e-3, rgba16f misses") {
  // Issue 17 part 3: emission's blend is a sum, and a float16 sum rounded toward zero (lavapipe)
  // loses about half an ulp per slice, so rgba16f misses on any ray of more than a few slices.
  // The default renderer therefore draws every emission frame into rgba32f.
  const auto h = amrvr::gen::make_preset("constant");
  const auto c = centre_of(h);
  const double ext = h.prob_hi[0] - h.prob_lo[0];
  for (const bool with_tf : {false, true}) {
    auto fd = frame(64, 64);
    fd.mode = render::RenderMode::Emission;
    fd.camera =
        render::Camera::perspective(c + amr::Vec3d{1.7, -1.3, 1.1} * ext, c, {0, 0, 1}, 40.0);
    if (with_tf)
      fd.tf = render::TransferFunction::preset("viridis", 0.0, 2.0, render::TfScale::Linear, 0.1);
    CAPTURE(with_tf);
    const auto raw16 = emission_vs_analytic(ctx(), h, fd, avk::TargetFormat::Rgba16f, false);
    const auto dflt = emission_vs_analytic(ctx(), h, fd, avk::TargetFormat::Rgba16f, true);
    const auto f32 = emission_vs_analytic(ctx(), h, fd, avk::TargetFormat::Rgba32f, false);
    MESSAGE("emission, " << std::string(with_tf ? "viridis TF" : "no TF") << ", "
                         << raw16.stats.slices
                         << " slices; relative error against C x L (p99.9 / max): rgba16f "
                         << raw16.p999_rel << " / " << raw16.max_rel << ", default ("
                         << std::string(avk::to_string(dflt.stats.target)) << ") " << dflt.p999_rel
                         << " / " << dflt.max_rel << ", rgba32f " << f32.p999_rel << " / "
                         << f32.max_rel);
    CHECK(raw16.stats.target == avk::TargetFormat::Rgba16f);
    CHECK(raw16.p999_rel > 2e-3); // why the default does not keep rgba16f
    CHECK(dflt.stats.target == avk::TargetFormat::Rgba32f);
    CHECK(dflt.stats.target_reason == render::TargetReason::EmissionAdditive);
    CHECK_FALSE(dflt.stats.float16_checked); // no prediction: none would spare an emission frame
    CHECK(dflt.max_rel < 2e-3);
    CHECK(f32.max_rel < 2e-3);
  }
}

namespace {
// Views of a box for the seam tests: orthographic and perspective along each axis (planes on
// cell and patch faces) and from four random directions.
std::vector<std::pair<std::string, render::Camera>> box_views(const amr::Hierarchy& h) {
  const auto c = centre_of(h);
  const double ext = h.prob_hi[0] - h.prob_lo[0];
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::pair<std::string, render::Camera>> cams;
  const amr::Vec3d axes[] = {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}};
  for (const auto& a : axes) {
    cams.emplace_back("ortho axis",
                      render::Camera::orthographic(
                          c, a, a[2] != 0 ? amr::Vec3d{0, 1, 0} : amr::Vec3d{0, 0, 1}, 1.3 * ext));
    cams.emplace_back(
        "perspective axis",
        render::Camera::perspective(c - 2.5 * ext * a, c,
                                    a[2] != 0 ? amr::Vec3d{0, 1, 0} : amr::Vec3d{0, 0, 1}, 40.0));
  }
  for (int k = 0; k < 4; ++k) {
    const amr::Vec3d d = glm::normalize(amr::Vec3d{u(rng), u(rng), u(rng)});
    cams.emplace_back("ortho random", render::Camera::orthographic(c, d, {0, 0, 1}, 1.8 * ext));
    cams.emplace_back("perspective random", render::Camera::perspective(
                                                c - (2.2 + u(rng)) * ext * d, c, {0, 0, 1}, 45.0));
  }
  return cams;
}
} // namespace

TEST_CASE_FIXTURE(GpuFixture, "slicer: the constant box split into many patches of one level "
                              "against one patch (rgba32f, 1e-6 on every pixel)") {
  // The seam test on one plane set: the constant preset's box as one grid, with the cells
  // of its level 0 and of its finest level, drawn as the kd-tree's cost-halved patches (64 and
  // 1,024 patches of that grid) and as one patch. Each segment of the one patch is the sum of the
  // many patches' segments on it, so only the float32 rounding of the split segments and of their
  // extra blends can differ. (With several levels the plane sets differ: next test.)
  const auto preset = amrvr::gen::make_preset("constant");
  double worst = 0.0;
  for (const int res : {0, preset.finest_level()}) {
    const auto one = one_grid_like(preset, res);
    for (const auto& [name, cam] : box_views(preset)) {
      CAPTURE(res);
      CAPTURE(name);
      auto fd = frame(48, 48);
      fd.camera = cam;
      fd.tf = render::TransferFunction::preset("viridis", 0.0, 2.0, render::TfScale::Linear, 0.1);
      avk::SliceRenderStats whole_stats, split_stats;
      const auto whole =
          slice(ctx(), one, fd, {.target = avk::TargetFormat::Rgba32f}, &whole_stats, true);
      const auto split =
          slice(ctx(), one, fd, {.target = avk::TargetFormat::Rgba32f}, &split_stats);
      REQUIRE(whole_stats.patches_drawn == 1);
      CHECK(split_stats.patches_drawn >= 64);
      double peak = 0.0;
      for (const double v : whole.rgba)
        peak = std::max(peak, v);
      CHECK(peak > 0.1);
      const double d = max_abs_diff(split, whole);
      MESSAGE("cells of level " << res << ", " << name << ": " << split_stats.patches_drawn
                                << " patches against one, max abs diff " << d);
      CHECK(d <= 1e-6);
      worst = std::max(worst, d);
    }
  }
  MESSAGE("one level, many patches vs one: worst " << worst);
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "slicer: many patches of a constant against one grid of it (rgba32f, 5e-6 on every pixel)") {
  const auto many = amrvr::gen::make_preset("constant");
  const auto one = one_grid_like(many);
  const auto cams = box_views(many);
  double worst = 0.0;
  int total_planeless = 0;
  for (const auto& [name, cam] : cams) {
    auto fd = frame(48, 48);
    fd.camera = cam;
    fd.tf = render::TransferFunction::preset("viridis", 0.0, 2.0, render::TfScale::Linear, 0.1);
    const auto a = slice(ctx(), many, fd, {.target = avk::TargetFormat::Rgba32f});
    avk::SliceRenderStats one_stats;
    const auto b = slice(ctx(), one, fd, {.target = avk::TargetFormat::Rgba32f}, &one_stats, true);
    REQUIRE(one_stats.patches_drawn == 1);
    double peak = 0.0;
    for (const double v : b.rgba)
      peak = std::max(peak, v);
    CHECK(peak > 0.1);
    const double all = max_abs_diff(a, b);
    // The segments of both tile the same path (a plane-less crossing by its midpoint sample), so
    // only float32 blending differs, on every pixel; count the pixels with a plane-less crossing.
    const auto rf = render::resolve(fd, many);
    const auto tree = amrvr::spatial::KdTree::build(many, rf.max_level);
    const render::CameraFrame cf(*rf.desc.camera, fd.width, fd.height);
    const auto planes = render::slice_planes(many, cf, rf.desc.samples_per_cell);
    const auto one_tree = amrvr::spatial::KdTree::build(one, 0, {.max_patch_cost_fraction = 0.0});
    int planeless = 0;
    for (int j = 0; j < fd.height; ++j)
      for (int i = 0; i < fd.width; ++i) {
        const render::Ray ray = cf.ray(i + 0.5, j + 0.5);
        if (has_planeless_crossing(many, tree, planes, ray) ||
            has_planeless_crossing(one, one_tree, planes, ray))
          ++planeless;
      }
    worst = std::max(worst, all);
    total_planeless += planeless;
    if (all > 1e-4) { // where it fails: the worst pixel's samples (coverage: count, sum of s)
      int wi = 0, wj = 0;
      double wd = -1.0;
      for (int j = 0; j < fd.height; ++j)
        for (int i = 0; i < fd.width; ++i)
          for (int k = 0; k < 4; ++k)
            if (std::abs(a.pixel(i, j)[k] - b.pixel(i, j)[k]) > wd) {
              wd = std::abs(a.pixel(i, j)[k] - b.pixel(i, j)[k]);
              wi = i;
              wj = j;
            }
      const auto ca =
          slice(ctx(), many, fd, {.target = avk::TargetFormat::Rgba32f, .coverage = true});
      const auto cb = slice(
          ctx(), one, fd, {.target = avk::TargetFormat::Rgba32f, .coverage = true}, nullptr, true);
      const auto [t0, t1] = clip_ray(cf.ray(wi + 0.5, wj + 0.5), many.prob_lo, many.prob_hi);
      MESSAGE("worst pixel " << wi << "," << wj << ": alpha " << a.pixel(wi, wj)[3] << " vs "
                             << b.pixel(wi, wj)[3] << "; samples " << ca.pixel(wi, wj)[0] << " vs "
                             << cb.pixel(wi, wj)[0] << ", sum s " << ca.pixel(wi, wj)[1] << " vs "
                             << cb.pixel(wi, wj)[1] << ", chord " << t1 - t0);
    }
    MESSAGE(name << ": max abs diff many patches vs one grid " << all << " over all pixels ("
                 << planeless << " with a plane-less crossing)");
    if (name == "ortho axis")
      CHECK(all < 1e-6); // axis-aligned ortho planes: every crossing has planes
  }
  CHECK(total_planeless > 0); // the midpoint samples are exercised
  MESSAGE("many vs one: worst " << worst);
  // 1e-6 holds on axis-aligned orthographic views (checked above, every pixel) and wherever both
  // sides draw the same planes (previous test). Elsewhere the measured worst is 1.01e-6
  // (lavapipe, perspective along an axis): the many-patch ray blends up to 16x more slices
  // (level-3 planes against level-0 ones), each rounding its float32 segment ends (ray-plane
  // divisions) and its float32 blend (half an ulp is 3e-8 at opacity 0.5), a hundred times and
  // more per ray.
  CHECK(worst < 5e-6);
}

TEST_CASE_FIXTURE(GpuFixture,
                  "slicer: a domain at 1e6 with cells of 1e-3 renders as at the origin (1e-4)") {
  const auto base = amrvr::gen::make_preset("small");
  const auto shifted = [&](double origin) {
    amr::Hierarchy h = base;
    const double cell = 1e-3;
    for (std::size_t a = 0; a < 3; ++a) {
      h.prob_lo[a] = origin;
      h.prob_hi[a] = origin + cell * base.levels[0].domain.length(static_cast<int>(a));
    }
    return h;
  };
  const auto near = shifted(0.0);
  const auto far = shifted(1e6);
  for (const auto sampling : {render::Sampling::Nearest, render::Sampling::Linear}) {
    auto fd = frame(64, 64);
    fd.sampling = sampling;
    const auto a = slice(ctx(), near, fd, {.target = avk::TargetFormat::Rgba32f});
    const auto b = slice(ctx(), far, fd, {.target = avk::TargetFormat::Rgba32f});
    double peak = 0.0;
    for (const double v : a.rgba)
      peak = std::max(peak, v);
    CHECK(peak > 0.05);
    const double d = max_abs_diff(a, b);
    MESSAGE(std::string(render::to_string(sampling))
            << ": max abs diff at 1e6 vs at the origin " << d);
    CHECK(d < 1e-4);
  }
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: classic segments stand for the plane spacing") {
  // Coverage mode adds (1, s) per sample: with Classic every s is Δ_L, with Exact they sum to
  // the chord, so the two G images differ; the sample counts agree but for exact's midpoint
  // samples of plane-less crossings (classic has none).
  const auto h = amrvr::gen::make_preset("small");
  auto fd = frame(48, 48);
  fd.max_level = 0;
  const auto rf = render::resolve(fd, h);
  const double delta0 = render::base_cell_size(h) / rf.desc.samples_per_cell;
  const auto classic = slice(ctx(), h, fd,
                             {.target = avk::TargetFormat::Rgba32f,
                              .segments = avk::SliceSegments::Classic,
                              .coverage = true});
  const auto exact = slice(ctx(), h, fd, {.target = avk::TargetFormat::Rgba32f, .coverage = true});
  double max_err = 0.0, samples = 0.0, differ = 0.0;
  for (int j = 0; j < fd.height; ++j)
    for (int i = 0; i < fd.width; ++i) {
      const double* pc = classic.pixel(i, j);
      const double* pe = exact.pixel(i, j);
      CHECK(pc[0] <= pe[0]); // exact adds a midpoint sample per plane-less crossing
      samples += pc[0];
      max_err = std::max(max_err, std::abs(pc[1] - pc[0] * delta0) / delta0);
      differ = std::max(differ, std::abs(pc[1] - pe[1]));
    }
  MESSAGE("classic: " << samples << " samples, max |sum s - n delta| / delta " << max_err);
  CHECK(samples > 1000);
  CHECK(max_err < 1e-3);
  CHECK(differ > 0.1 * delta0);
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: explicit patch order and the fragment counter") {
  const auto h = amrvr::gen::make_preset("small");
  auto fd = frame(48, 40);
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  const auto order = tree.back_to_front(rf.desc.camera->eye);
  REQUIRE(order.size() > 4);
  avk::SliceRenderer gpu(ctx(), h, {.target = avk::TargetFormat::Rgba32f, .count_fragments = true});
  avk::SliceRenderStats all_stats, none_stats, half_stats;
  const auto all = gpu.render(tree, rf, &all_stats);
  const auto same = gpu.render(tree, rf, order, nullptr);
  CHECK(max_abs_diff(all, same) == 0.0);
  const auto none = gpu.render(tree, rf, std::span<const int>{}, &none_stats);
  CHECK(none_stats.patches_drawn == 0);
  CHECK(*std::max_element(none.rgba.begin(), none.rgba.end()) == 0.0);
  CHECK(none_stats.fragments == 0);
  const std::vector<int> half(order.begin(),
                              order.begin() + static_cast<std::ptrdiff_t>(order.size() / 2));
  (void)gpu.render(tree, rf, half, &half_stats);
  CHECK(half_stats.patches_drawn + half_stats.patches_skipped == static_cast<int>(half.size()));
  const bool have_query = gpu.counts_fragments();
  if (have_query) {
    CHECK(all_stats.fragments > 0);
    CHECK(half_stats.fragments < all_stats.fragments);
  }
  MESSAGE("fragments: all " << all_stats.fragments << ", half the patches "
                            << half_stats.fragments);
  const std::vector<int> bad{static_cast<int>(tree.patches().size())};
  CHECK_THROWS_AS((void)gpu.render(tree, rf, bad), amrvr::DataError);
  avk::SliceRenderer plain(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
  avk::SliceRenderStats plain_stats;
  (void)plain.render(tree, rf, &plain_stats);
  CHECK(plain_stats.fragments == 0); // not asked: no query
}

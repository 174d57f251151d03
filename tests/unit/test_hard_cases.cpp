// Issue 7's numerically hard cases on the CPU renderer and the opacity arithmetic, each against an
// independent oracle (long double, an analytic path length, a hand-composited ray) with its bound
// stated next to the check. docs/numerics.md says what each case breaks in a naive renderer.
#include "support/render_oracles.hpp"

#include "gen/presets.hpp"
#include "render/cpu_renderer.hpp"
#include "render/opacity.hpp"
#include "render/ray_walker.hpp"
#include "render/stagnation.hpp"
#include "spatial/kd_tree.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <string>
#include <vector>

using namespace amrvr;
using amrvr::test::flat_tf;
using render::Camera;
using render::CameraFrame;
using render::CpuIntegration;
using render::CpuRenderOptions;
using render::FrameDescription;
using render::RenderMode;
using render::Sampling;
using render::TransferFunction;

namespace {

long double ref_opacity(long double a, long double e) {
  return -std::expm1l(e * std::log1pl(-a));
}

// Exponents 2^-20 .. 2^4 (every power of two and a few between) and opacities 1e-7 .. 1 - 1e-7
// (logarithmic in α and in 1 - α).
std::vector<double> exponents() {
  std::vector<double> e;
  for (int k = -20; k <= 4; ++k) {
    e.push_back(std::ldexp(1.0, k));
    e.push_back(std::ldexp(1.37, k));
  }
  return e;
}
std::vector<double> opacities() {
  std::vector<double> a;
  for (int k = 0; k <= 60; ++k) {
    const double x = std::pow(10.0, -7.0 + 6.7 * k / 60.0); // 1e-7 .. 0.5
    a.push_back(x);
    a.push_back(1.0 - x); // 0.5 .. 1 - 1e-7
  }
  return a;
}

} // namespace

// ---- hard case 2: opacity correction ---------------------------------------------------------

TEST_CASE("hard case 2: corrected opacity -expm1(e log1p(-a)) matches long double to 1e-5 "
          "(measured ~1e-15)") {
  double worst = 0.0;
  for (const double e : exponents())
    for (const double a : opacities()) {
      const long double want = ref_opacity(a, e);
      const double got = render::corrected_opacity(a, e);
      const double rel = static_cast<double>(std::abs((got - want) / want));
      worst = std::max(worst, rel);
      if (!(rel <= 1e-5)) {
        CAPTURE(a);
        CAPTURE(e);
        CHECK(rel <= 1e-5);
      }
    }
  std::printf("hard case 2: double corrected_opacity worst relative error %.3g\n", worst);
  CHECK(worst <= 1e-13); // the stable form is a few ulps; the bound is 1e-5
  // The renderer's segment form and its limits.
  CHECK(render::segment_opacity_stable(0.5, 0.0, 1.0) == 0.0);
  CHECK(render::segment_opacity_stable(1.0, 1e-30, 1.0) == 1.0);
  CHECK(render::segment_opacity_stable(std::numeric_limits<double>::quiet_NaN(), 1.0, 1.0) == 0.0);
  CHECK(render::segment_opacity_stable(0.3, 2.0, 4.0) ==
        doctest::Approx(1.0 - std::sqrt(0.7)).epsilon(1e-15));
  // The naive double form 1 - pow(1 - a, e) fails the bound somewhere on the same grid (the
  // result is a difference of two numbers within 1e-13 of 1).
  double worst_naive = 0.0;
  for (const double e : exponents())
    for (const double a : opacities()) {
      const long double want = ref_opacity(a, e);
      const double naive = 1.0 - std::pow(1.0 - a, e);
      worst_naive = std::max(worst_naive, static_cast<double>(std::abs((naive - want) / want)));
    }
  std::printf("hard case 2: naive double 1 - pow(1 - a, e) worst relative error %.3g\n",
              worst_naive);
  CHECK(worst_naive > 1e-5);
}

TEST_CASE("hard case 2: the slicer's float32 log1p_ and expm1_ (opacity.glsl, mirrored in C++) are "
          "within 2e-6 relative") {
  // Against long double at the same float argument, on both sides of the series' boundary
  // |x| = 1/16, ulp by ulp, and over the range the opacity reaches (log1p_ of -alpha in (-1, 0],
  // expm1_ of any non-positive product) and beyond it. The series is good to 1e-8; what is left
  // above the boundary is the rounding of 1 + x and of exp(x) - 1.
  std::vector<float> xs;
  for (int k = 0; k <= 200; ++k) {
    const auto m = static_cast<float>(std::pow(10.0, -9.0 + 9.0 * k / 200.0)); // 1e-9 .. 1
    xs.push_back(-m);
    xs.push_back(m);
  }
  for (float lo = 0.0625F, hi = 0.0625F; hi < 0.0625F + 1e-6F;
       lo = std::nextafter(lo, 0.0F), hi = std::nextafter(hi, 1.0F))
    for (const float x : {lo, hi, -lo, -hi})
      xs.push_back(x);
  double worst_log = 0.0, worst_exp = 0.0;
  for (const float x : xs) {
    if (x > -1.0F) {
      const long double want = std::log1pl(x);
      worst_log =
          std::max(worst_log, static_cast<double>(std::abs((render::log1p_f32(x) - want) / want)));
    }
    const long double want = std::expm1l(x);
    worst_exp =
        std::max(worst_exp, static_cast<double>(std::abs((render::expm1_f32(x) - want) / want)));
  }
  std::printf("hard case 2: float32 log1p_ worst relative error %.3g, expm1_ %.3g\n", worst_log,
              worst_exp);
  CHECK(worst_log <= 2e-6);
  CHECK(worst_exp <= 2e-6);
  // Both are exact at 0, and keep the sign and scale of tiny arguments (no flush to 0).
  CHECK(render::log1p_f32(0.0F) == 0.0F);
  CHECK(render::expm1_f32(0.0F) == 0.0F);
  CHECK(render::log1p_f32(-1e-30F) == -1e-30F);
  CHECK(render::expm1_f32(-1e-30F) == -1e-30F);
}

TEST_CASE("hard case 2: the slicer's float32 opacity slice_dvr_opacity_f32 (opacity.glsl in C++ "
          "float) within 1e-5 relative") {
  // -expm1_(s * log1p_(-a) / ref) in float, as slice.frag evaluates it (the GPU runs the same
  // function, checked against this one by tests/gpu/test_opacity_mirror.cpp), against long
  // double at the SAME float inputs (rounding α to float is not the formula's fault); and the
  // naive float form, which fails.
  double worst = 0.0, worst_naive = 0.0, worst_a = 0.0, worst_e = 0.0;
  for (const double e : exponents())
    for (const double a : opacities())
      for (const float ref : {1.0F, 0.25F}) { // s = e · ref exactly: the same e for both
        const float af = static_cast<float>(a), ef = static_cast<float>(e);
        if (!(af < 1.0F)) continue;
        const long double want = ref_opacity(af, ef);
        const double got = render::slice_dvr_opacity_f32(af, ef * ref, ref);
        const double rel = static_cast<double>(std::abs((got - want) / want));
        if (rel > worst) {
          worst = rel;
          worst_a = a;
          worst_e = e;
        }
        const double naive = render::corrected_opacity_naive_f32(af, ef);
        worst_naive = std::max(worst_naive, static_cast<double>(std::abs((naive - want) / want)));
      }
  std::printf(
      "hard case 2: float32 slice_dvr_opacity worst relative error %.3g (at a = %.3g, e = %.3g); "
      "naive 1 - pow(1 - a, e) in float %.3g\n",
      worst, worst_a, worst_e, worst_naive);
  CHECK(worst <= 1e-5);
  CHECK(worst_naive > 1e-2); // the naive form is useless there (1.0 at worst)
  // The limits slice.frag relies on: opaque stays opaque on any segment with length, nothing
  // without length or without opacity.
  CHECK(render::slice_dvr_opacity_f32(1.0F, 1e-30F, 1.0F) == 1.0F);
  CHECK(render::slice_dvr_opacity_f32(1.0F, 0.0F, 1.0F) == 0.0F);
  CHECK(render::slice_dvr_opacity_f32(0.5F, 0.0F, 1.0F) == 0.0F);
  CHECK(render::slice_dvr_opacity_f32(0.0F, 2.0F, 1.0F) == 0.0F);
}

// ---- hard case 1 (engine part): float16 stagnation prediction --------------------------------

TEST_CASE("hard case 1: float16 stall alpha obeys the half-ulp condition a(1 - A) <= ulp(A)/2") {
  // Independent of the simulation's loop: at the stall value A, one more slice must round back
  // (increment at most half an ulp of A, up to the rounding of a itself to float16), and one ulp
  // below A it must not have stalled (increment at least a quarter ulp, since ulps at most halve
  // across a binade).
  for (double a = 1e-6; a < 0.5; a *= 1.7) {
    CAPTURE(a);
    const double A = render::float16_stall_alpha(a);
    REQUIRE(A > 0.0);
    if (A >= 1.0) continue;
    int ex = 0;
    (void)std::frexp(A, &ex);
    const double ulp = std::ldexp(1.0, ex - 11); // binary16: 11 significant bits
    const double af = static_cast<float>(a);
    const double inc = af * (1.0 - A);
    CHECK(inc <= 0.5 * ulp * (1 + 1e-3)); // 1e-3: the blend's own float rounding before binary16
    CHECK(inc >= 0.25 * ulp * (1 - 1e-3));
    // Round toward zero: stalls once the increment is below a whole ulp, at no more alpha.
    const double Az = render::float16_stall_alpha(a, render::HalfRounding::TowardZero);
    CHECK(Az <= A);
    if (Az < 1.0) {
      (void)std::frexp(Az, &ex);
      const double ulpz = std::ldexp(1.0, ex - 11);
      CHECK(af * (1.0 - Az) <= ulpz * (1 + 1e-3));
      CHECK(af * (1.0 - Az) >= 0.5 * ulpz * (1 - 1e-3));
    }
  }
  CHECK(render::round_to_half(0.1, render::HalfRounding::TowardZero) < 0.1);
  CHECK(render::round_to_half(-0.1, render::HalfRounding::TowardZero) > -0.1);
  CHECK(render::round_to_half(0.5, render::HalfRounding::TowardZero) == 0.5);
  // Numbers worth knowing (docs/numerics.md): slices of 1e-4 stall near 0.2, of 1e-3 near 0.9.
  CHECK(render::float16_stall_alpha(1e-4) == doctest::Approx(0.2).epsilon(0.15));
  CHECK(render::float16_stall_alpha(1e-3) > 0.6);
  CHECK(render::float16_stall_alpha(0.05) > 0.99);
}

TEST_CASE("hard case 1: the stagnation predictor flags thin slices and passes thick ones") {
  // Thick slices (a = 0.05, 40 of them): float16 only rounds, no stall.
  // (Rounding to nearest; toward zero each of the 40 blends may lose up to an ulp, 2^-11.)
  const std::vector<render::SliceRun> thick = {{0.05, 40}};
  const auto p0 =
      render::predict_float16_stagnation(thick, 2e-3, render::HalfRounding::NearestEven);
  CHECK_FALSE(p0.stagnates);
  const auto p0z = render::predict_float16_stagnation(thick);
  CHECK(p0z.accumulation.deficit >= 0.0);
  CHECK(p0z.accumulation.deficit <= 40 * std::ldexp(1.0, -11));
  CHECK(p0.accumulation.exact_alpha == doctest::Approx(1.0 - std::pow(0.95, 40)).epsilon(1e-12));
  CHECK(std::abs(p0.accumulation.deficit) < 2e-3);
  // The same optical depth in 2^12 times thinner slices stalls early.
  const double a_thin = render::corrected_opacity(0.05, 1.0 / 4096);
  const std::vector<render::SliceRun> thin = {{a_thin, 40 * 4096}};
  const auto p1 = render::predict_float16_stagnation(thin);
  CHECK(p1.stagnates);
  CHECK(p1.accumulation.stalled_run == 0);
  CHECK(p1.accumulation.exact_alpha == doctest::Approx(p0.accumulation.exact_alpha).epsilon(1e-9));
  CHECK(p1.accumulation.deficit > 0.5);
  // A ray through a coarse back part then deep levels (the `deep` preset's shape): the coarse
  // part builds up A, the fine slices then add nothing.
  std::vector<render::SliceRun> deep;
  for (int l = 0; l <= 15; ++l)
    deep.push_back({render::corrected_opacity(0.2, std::ldexp(1.0, -l)), 8});
  const auto p2 = render::predict_float16_stagnation(deep);
  CHECK(p2.stagnates == (p2.accumulation.deficit > 2e-3));
  CHECK(p2.accumulation.stalled_run > 0);
  std::printf("hard case 1: deep-shaped ray exact %.6f float16 %.6f deficit %.2e (stalled in run "
              "%d at %.4f)\n",
              p2.accumulation.exact_alpha, p2.accumulation.float16_alpha, p2.accumulation.deficit,
              p2.accumulation.stalled_run, p2.accumulation.stall_alpha);
}

TEST_CASE("hard case 1: the per-frame float16 check flags many thin slices, not few thick ones") {
  // A 16-cell cube of constant material, opacity 0.03 per cell: at 1 slice per cell the frame is
  // safe; at 256 the slices (a ~ 1.2e-4) stall a float16 target near 0.12 of an exact ~0.39.
  amr::Hierarchy h;
  h.name = "test:slab";
  h.fields = {"v"};
  h.prob_hi = {1, 1, 1};
  amr::Level l0;
  l0.domain = {{0, 0, 0}, {15, 15, 15}};
  l0.grids = {{l0.domain, {}}};
  h.levels = {l0};
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.0; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  for (const double spc : {1.0, 256.0}) {
    CAPTURE(spc);
    FrameDescription f;
    f.width = f.height = 16;
    f.camera = Camera::orthographic({0.5, 0.5, 0.5}, {0.1, 0.15, 1.0}, {0, 1, 0}, 0.6);
    f.tf = flat_tf(0.03);
    f.samples_per_cell = spc;
    const auto rf = render::resolve(f, h);
    const auto fs = render::predict_frame_float16_stagnation(h, tree, rf);
    CHECK(fs.stagnates == (spc > 1.0));
    CHECK(fs.pixel_x >= 0);
    // The runs along the centre ray hold the whole path: Σ count · spacing = path length.
    const auto ray = CameraFrame(*rf.desc.camera, 16, 16).ray(8.5, 8.5);
    const auto runs = render::slice_runs_along(h, tree, rf, ray);
    double slices = 0.0;
    for (const auto& r : runs)
      slices += static_cast<double>(r.count);
    const double L = test::path_length(ray, h.prob_lo, h.prob_hi);
    const double step =
        (1.0 / 16 / spc) / glm::dot(ray.dir, glm::normalize(render::Vec3{0.1, 0.15, 1.0}));
    CHECK(std::abs(slices - L / step) <= static_cast<double>(runs.size())); // rounding per crossing
  }
  FrameDescription e;
  e.mode = RenderMode::Emission;
  e.tf = flat_tf(0.03);
  e.samples_per_cell = 256;
  CHECK_FALSE(render::predict_frame_float16_stagnation(h, tree, render::resolve(e, h))
                  .stagnates); // additive: no stall model
}

namespace {

// Worst |A - analytic| over the pixels of two views (perspective into the refinement point, and an
// orthographic one with every pixel inside level 15) of `deep` filled with a constant medium, for
// each max level 0..15.
double deep_constant_worst(CpuIntegration integration, double alpha) {
  amr::Hierarchy h = gen::make_preset("deep");
  REQUIRE(h.num_levels() == 16);
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.0; });
  const double ref = render::base_cell_size(h);
  const double sigma = render::extinction(alpha, ref);
  const auto& fine = h.levels.back().grids.front().box;
  const auto [flo, fhi] = h.world_bounds(h.finest_level(), fine);
  const render::Vec3 c = 0.5 * (flo + fhi);
  const std::vector<Camera> cams = {
      Camera::perspective(c + render::Vec3{1.3, 0.9, 0.7}, c, {0, 0, 1}, 20.0),
      Camera::orthographic(c, {0.3, -0.5, -0.8}, {0, 0, 1}, 2e-4),
  };
  double worst = 0.0;
  for (int level = 0; level <= h.finest_level(); ++level) {
    const auto tree = spatial::KdTree::build(h, level);
    double worst_level = 0.0;
    for (const auto& cam : cams) {
      FrameDescription f;
      f.camera = cam;
      f.width = f.height = 12;
      f.max_level = level;
      f.tf = flat_tf(alpha);
      f.reference_length = ref;
      f.samples_per_cell = 1.0;
      const auto r = render::render_cpu(h, tree, f, {.threads = 2, .integration = integration});
      const CameraFrame cf(cam, f.width, f.height);
      for (int j = 0; j < f.height; ++j)
        for (int i = 0; i < f.width; ++i) {
          const double L = test::path_length(cf.ray(i + 0.5, j + 0.5), h.prob_lo, h.prob_hi);
          worst_level =
              std::max(worst_level, std::abs(r.image.pixel(i, j)[3] + std::expm1(-sigma * L)));
        }
    }
    CAPTURE(level);
    CHECK(worst_level <= 2e-3);
    worst = std::max(worst, worst_level);
  }
  return worst;
}

} // namespace

TEST_CASE("hard case 1: the deep preset filled with a constant medium is within 2e-3 of analytic "
          "at every level (exact)") {
  const double worst = deep_constant_worst(CpuIntegration::Exact, 0.02);
  std::printf("hard case 1: deep constant medium, levels 0..15, exact: max |A - analytic| %.2e\n",
              worst);
  CHECK(worst <= 1e-9);
}

TEST_CASE("hard case 1: deep constant medium in slice integration within 2e-3 at every level") {
  // Failed at 3e-2 .. 4e-2 while a patch crossing with no slice plane in it contributed nothing
  // (at level 0 such a corner crossing can be most of a 1/8-unit cell). Now it gets one sample at
  // its midpoint standing for the whole crossing (RenderStats::crossing_samples), as on the GPU.
  const double worst = deep_constant_worst(CpuIntegration::Slice, 0.02);
  std::printf("hard case 1: deep constant medium, levels 0..15, slice: max |A - analytic| %.2e\n",
              worst);
  CHECK(worst <= 2e-3);
}

// ---- hard case 3: axis-aligned, nearly axis-aligned, diagonal and grazing views ---------------

TEST_CASE("hard case 3: views along axes, 1e-6 rad off, the diagonal and grazing give the oblique "
          "bound") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.7; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const render::Vec3 c = 0.5 * (h.prob_lo + h.prob_hi);
  const double alpha = 0.05, ref = 0.25, sigma = render::extinction(alpha, ref);
  const double eps = 1e-6; // radians
  struct V {
    std::string name;
    Camera cam;
  };
  std::vector<V> views;
  const render::Vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const render::Vec3 ups[3] = {{0, 0, 1}, {0, 0, 1}, {0, 1, 0}};
  for (int a = 0; a < 3; ++a)
    for (const double sgn : {1.0, -1.0}) {
      const render::Vec3 d = sgn * axes[a];
      views.push_back({"along axis " + std::to_string(a) + (sgn > 0 ? "+" : "-"),
                       Camera::orthographic(c, d, ups[a], 2.6, 2.2)});
      const render::Vec3 off = glm::normalize(d + eps * ups[a]);
      views.push_back(
          {"1e-6 off axis " + std::to_string(a), Camera::orthographic(c, off, ups[a], 2.6, 2.2)});
      views.push_back({"perspective along axis " + std::to_string(a),
                       Camera::perspective(c - 4.0 * d, c, ups[a], 40.0)});
    }
  views.push_back({"main diagonal", Camera::orthographic(c, {1, 1, 1}, {0, 0, 1}, 3.5)});
  views.push_back({"main diagonal perspective",
                   Camera::perspective(c - render::Vec3{3, 3, 3}, c, {0, 0, 1}, 40.0)});
  views.push_back({"grazing the z faces", Camera::orthographic(c, {1, 0.2, 1e-4}, {0, 0, 1}, 3.0)});
  views.push_back({"grazing the y faces", Camera::orthographic(c, {0.3, 2e-5, 1}, {0, 1, 0}, 3.0)});
  // The oblique reference: the existing constant-medium tests hold 1e-9 relative (exact) and a
  // path-length deficit <= 2 % (slice; with midpoint samples for plane-less crossings it is ~0).
  std::vector<double> slice_deficits;
  for (const auto& v : views) {
    CAPTURE(v.name);
    FrameDescription f;
    f.camera = v.cam;
    f.width = 25;
    f.height = 21;
    f.tf = flat_tf(alpha);
    f.reference_length = ref;
    const auto ex = render::render_cpu(h, tree, f, {.threads = 2});
    const auto sl =
        render::render_cpu(h, tree, f, {.threads = 2, .integration = CpuIntegration::Slice});
    f.tf.reset();
    f.mode = RenderMode::Emission;
    const auto em =
        render::render_cpu(h, tree, f, {.threads = 2, .integration = CpuIntegration::Slice});
    const CameraFrame cf(v.cam, f.width, f.height);
    double deficit = 0.0, total = 0.0;
    int hits = 0;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        const double L = test::path_length(cf.ray(i + 0.5, j + 0.5), h.prob_lo, h.prob_hi);
        hits += L > 0.0;
        const double want = -std::expm1(-sigma * L);
        for (int ch = 0; ch < 4; ++ch) {
          REQUIRE(std::isfinite(ex.image.pixel(i, j)[ch]));
          REQUIRE(std::isfinite(sl.image.pixel(i, j)[ch]));
        }
        // No seam: every pixel analytic (a seam is a pixel that loses or doubles a face's slab).
        CHECK(std::abs(ex.image.pixel(i, j)[3] - want) <= 1e-9 * want + 1e-14);
        const double got = em.image.pixel(i, j)[3];
        CHECK(got <= L * (1 + 1e-12) + 1e-14); // never doubled
        deficit += L - got;
        total += L;
      }
    CHECK(hits > 0);
    std::printf("hard case 3: %s: slice path-length deficit %.2g %% (%lld plane-less crossings)\n",
                v.name.c_str(), 100.0 * deficit / total,
                static_cast<long long>(em.stats.crossing_samples));
    if (v.name.rfind("along", 0) == 0 || v.name.rfind("perspective along", 0) == 0 ||
        v.name.rfind("1e-6", 0) == 0)
      CHECK(deficit <= 0.02 * total);
    else
      slice_deficits.push_back(deficit / total);
  }
  // Diagonal and grazing views: checked in the case below (they lost 2.2 % .. 3.6 % while
  // plane-less crossings contributed nothing).
  CHECK(slice_deficits.size() == 4);
}

TEST_CASE("hard case 3: slice integration along the diagonal and grazing within the oblique 2 % "
          "deficit") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.7; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const render::Vec3 c = 0.5 * (h.prob_lo + h.prob_hi);
  for (const auto& cam : {Camera::orthographic(c, {1, 1, 1}, {0, 0, 1}, 3.5),
                          Camera::perspective(c - render::Vec3{3, 3, 3}, c, {0, 0, 1}, 40.0),
                          Camera::orthographic(c, {1, 0.2, 1e-4}, {0, 0, 1}, 3.0),
                          Camera::orthographic(c, {0.3, 2e-5, 1}, {0, 1, 0}, 3.0)}) {
    FrameDescription f;
    f.camera = cam;
    f.width = 25;
    f.height = 21;
    f.mode = RenderMode::Emission;
    const auto em =
        render::render_cpu(h, tree, f, {.threads = 2, .integration = CpuIntegration::Slice});
    const CameraFrame cf(cam, f.width, f.height);
    double deficit = 0.0, total = 0.0;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        const double L = test::path_length(cf.ray(i + 0.5, j + 0.5), h.prob_lo, h.prob_hi);
        deficit += L - em.image.pixel(i, j)[3];
        total += L;
      }
    CHECK(deficit <= 0.02 * total);
  }
}

// ---- hard case 4: the eye inside, on split planes, on patch corners ---------------------------

TEST_CASE("hard case 4: eyes inside the domain, on kd split planes and on patch corners: each "
          "patch once, no NaN") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 2.0; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const render::RayWalker walker(h, tree);
  std::vector<std::pair<std::string, render::Vec3>> eyes;
  const render::Vec3 c = 0.5 * (h.prob_lo + h.prob_hi);
  eyes.push_back({"centre", c});
  // Exactly on split planes (the walker's own face formula gives the same doubles).
  int n_split = 0;
  for (const auto& node : tree.nodes()) {
    if (node.axis < 0 || n_split >= 6) continue;
    render::Vec3 e = c + render::Vec3{0.013, -0.021, 0.017};
    e[node.axis] = walker.fine_to_world(node.axis, node.split);
    eyes.push_back({"split plane " + std::to_string(n_split++), e});
  }
  // Exactly on patch corners (low corner of a level-2 patch, high corner of another).
  int n_corner = 0;
  for (std::size_t p = 0; p < tree.patches().size() && n_corner < 6;
       p += tree.patches().size() / 6 + 1) {
    const auto& patch = tree.patches()[p];
    render::Vec3 lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = walker.fine_to_world(a, patch.fine_box.lo[a]);
      hi[a] = walker.fine_to_world(a, patch.fine_box.hi[a] + 1);
    }
    eyes.push_back({"patch corner lo " + std::to_string(p), lo});
    eyes.push_back({"patch corner hi " + std::to_string(p), hi});
    ++n_corner;
  }
  REQUIRE(eyes.size() >= 10);
  for (const auto& [name, eye] : eyes) {
    CAPTURE(name);
    // Wide field of view: the rays start at the eye (the "near plane" is the eye itself and
    // cuts every patch around it).
    const Camera cam =
        Camera::perspective(eye, eye + render::Vec3{0.3, 0.7, -0.4}, {0, 0, 1}, 150.0);
    FrameDescription f;
    f.camera = cam;
    f.width = f.height = 21;
    f.mode = RenderMode::Emission;
    const auto em = render::render_cpu(h, tree, f, {.threads = 2});
    const CameraFrame cf(cam, f.width, f.height);
    std::vector<render::PatchSegment> segs;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        const render::Ray ray = cf.ray(i + 0.5, j + 0.5);
        const double L = test::path_length(ray, h.prob_lo, h.prob_hi);
        const double* px = em.image.pixel(i, j);
        REQUIRE(std::isfinite(px[0]));
        REQUIRE(std::isfinite(px[3]));
        // A missing patch loses its length, a doubled one adds it.
        CHECK(std::abs(px[3] - L) <= 1e-12 * (1 + L));
        CHECK(std::abs(px[0] - 2.0 * L) <= 2e-12 * (1 + L));
        walker.patches_along(ray, segs);
        std::set<int> seen;
        double t = segs.empty() ? 0.0 : segs.front().t0;
        for (const auto& s : segs) {
          CHECK(seen.insert(s.patch).second); // a convex patch is entered once
          CHECK(s.t0 == t);                   // tiles the ray: no gap, no overlap
          t = s.t1;
        }
      }
  }
}

// ---- hard case 5: extreme values, NaN/Inf, a zero value range -------------------------------

TEST_CASE("hard case 5: values 1e-30..1e30 with a log TF, NaN and Inf cells, a constant field") {
  // One row of 61 unit cells along x: v_k = 10^(k - 30), with NaN at k = 7 and 20, +Inf at 33,
  // -Inf at 40. An orthographic ray along +x composites them front to back; the oracle
  // composites tf.lookup(v_k) in long double.
  amr::Hierarchy h;
  h.name = "test:extreme";
  h.fields = {"v"};
  h.prob_lo = {0, 0, 0};
  h.prob_hi = {61, 1, 1};
  amr::Level l0;
  l0.domain = {{0, 0, 0}, {60, 0, 0}};
  l0.grids = {{l0.domain, {}}};
  h.levels = {l0};
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  auto value = [&](int k) {
    if (k == 7 || k == 20) return nan;
    if (k == 33) return inf;
    if (k == 40) return -inf;
    return std::pow(10.0, k - 30);
  };
  amr::fill_from_function(
      h, [&](int, const amr::Vec3d& p) { return value(static_cast<int>(std::floor(p[0]))); });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const TransferFunction tf =
      TransferFunction::preset("magma", 1e-30, 1e30, render::TfScale::Log, 0.08);
  FrameDescription f;
  f.camera = Camera::orthographic({30.5, 0.5, 0.5}, {1, 0, 0}, {0, 0, 1}, 0.5);
  f.width = f.height = 1;
  f.tf = tf;
  f.reference_length = 1.0;
  const auto r = render::render_cpu(h, tree, f);
  long double C[3] = {0, 0, 0}, A = 0;
  for (int k = 0; k <= 60; ++k) {
    const auto t = tf.lookup(value(k));
    const long double a = t[3];
    for (int ch = 0; ch < 3; ++ch)
      C[ch] += (1 - A) * a * t[static_cast<std::size_t>(ch)];
    A += (1 - A) * a;
  }
  for (int ch = 0; ch < 3; ++ch)
    CHECK(r.image.rgba[static_cast<std::size_t>(ch)] ==
          doctest::Approx(static_cast<double>(C[ch])).epsilon(1e-12));
  CHECK(r.image.rgba[3] == doctest::Approx(static_cast<double>(A)).epsilon(1e-12));
  CHECK(A > 0.5);
  CHECK(r.stats.nonfinite_samples == 4); // NaN, NaN, +Inf, -Inf: transparent and counted
  // Emission without a TF: ∫ f ds over the finite cells only, 1e30 and 1e-30 together.
  f.tf.reset();
  f.mode = RenderMode::Emission;
  const auto em = render::render_cpu(h, tree, f);
  long double sum = 0;
  for (int k = 0; k <= 60; ++k)
    if (std::isfinite(value(k))) sum += value(k);
  CHECK(em.image.rgba[0] == doctest::Approx(static_cast<double>(sum)).epsilon(1e-14));
  CHECK(em.image.rgba[3] == doctest::Approx(57.0).epsilon(1e-15)); // path through finite cells
  CHECK(em.stats.nonfinite_samples == 4);

  // A constant field: zero value range. The default TF (viridis over [v, v]) maps v to u = 0.5
  // (documented in transfer_function.hpp); an explicit ramp over [v, v] does the same: finite,
  // analytic 1 - exp(-σL) with α = the ramp's middle entry.
  amr::Hierarchy cst = test::multi_level_hierarchy();
  amr::fill_from_function(cst, [](int, const amr::Vec3d&) { return 3.25; });
  const spatial::KdTree ct = spatial::KdTree::build(cst);
  for (const bool explicit_tf : {false, true}) {
    CAPTURE(explicit_tf);
    FrameDescription g;
    g.camera = Camera::orthographic({0.0, 0.75, 1.5}, {0.2, -1.0, 0.3}, {0, 0, 1}, 3.0);
    g.width = g.height = 9;
    if (explicit_tf)
      g.tf = TransferFunction::preset("grey", 3.25, 3.25, render::TfScale::Linear, 0.4);
    const auto rf = render::resolve(g, cst);
    REQUIRE(rf.desc.tf.has_value());
    const double a = rf.desc.tf->lookup(3.25)[3];
    CHECK(a > 0.0);
    const double sigma = render::extinction(a, rf.desc.reference_length);
    const auto out = render::render_cpu(cst, ct, rf, {.threads = 2});
    const CameraFrame cf(*rf.desc.camera, g.width, g.height);
    for (int j = 0; j < g.height; ++j)
      for (int i = 0; i < g.width; ++i) {
        const double L = test::path_length(cf.ray(i + 0.5, j + 0.5), cst.prob_lo, cst.prob_hi);
        CHECK(out.image.pixel(i, j)[3] == doctest::Approx(-std::expm1(-sigma * L)).epsilon(1e-9));
      }
  }
}

// ---- hard case 6: large coordinates ----------------------------------------------------------

TEST_CASE("hard case 6: prob_lo at 1e6 with 1e-3 cells matches the origin within 1e-4 (every "
          "integration)") {
  auto make = [](const render::Vec3& origin) {
    amr::Hierarchy h = test::multi_level_hierarchy();
    const render::Vec3 size = 1e-3 * (h.prob_hi - h.prob_lo);
    h.prob_lo = origin;
    h.prob_hi = origin + size;
    amr::fill_from_function(h, [origin](int, const amr::Vec3d& p) {
      const render::Vec3 q = 1e3 * (p - origin);
      return std::exp(-(q[0] - 1.0) * (q[0] - 1.0) - (q[1] - 0.7) * (q[1] - 0.7) -
                      (q[2] - 1.0) * (q[2] - 1.0));
    });
    return h;
  };
  const render::Vec3 far{1e6, 1e6, -1e6}, zero{0, 0, 0};
  const amr::Hierarchy a = make(zero), b = make(far);
  const spatial::KdTree ta = spatial::KdTree::build(a), tb = spatial::KdTree::build(b);
  const render::Vec3 look{0.5e-3, 0.6e-3, 1.2e-3};
  for (const bool ortho : {false, true})
    for (const Sampling sampling : {Sampling::Nearest, Sampling::Linear})
      for (const CpuIntegration integ : {CpuIntegration::Exact, CpuIntegration::Slice}) {
        CAPTURE(ortho);
        CAPTURE(render::to_string(sampling));
        CAPTURE(static_cast<int>(integ));
        FrameDescription f;
        f.width = 20;
        f.height = 16;
        f.sampling = sampling;
        f.samples_per_cell = 2.0;
        f.tf = TransferFunction::preset("coolwarm", 0.0, 1.0, render::TfScale::Linear, 0.5);
        auto cam = [&](const render::Vec3& o) {
          return ortho ? Camera::orthographic(o + look, {-0.4, -0.7, 0.3}, {0, 0, 1}, 3e-3)
                       : Camera::perspective(o + render::Vec3{3e-3, 2.4e-3, 2.9e-3}, o + look,
                                             {0, 0, 1}, 45.0);
        };
        f.camera = cam(zero);
        const CpuRenderOptions opt{.threads = 2, .integration = integ};
        const auto ra = render::render_cpu(a, ta, f, opt);
        f.camera = cam(far);
        const auto rb = render::render_cpu(b, tb, f, opt);
        double max_diff = 0.0, total = 0.0;
        for (std::size_t i = 0; i < ra.image.rgba.size(); ++i) {
          REQUIRE(std::isfinite(rb.image.rgba[i]));
          max_diff = std::max(max_diff, std::abs(ra.image.rgba[i] - rb.image.rgba[i]));
          total += ra.image.rgba[i];
        }
        CHECK(total > 1.0);
        CHECK(max_diff <= 1e-4);
      }
}

// ---- hard case 7: single-cell patches, 1x1xN grids, 10,000 patches on one ray ---------------

TEST_CASE("hard case 7: single-cell grids, a 1x1xN grid and a ray through 10,000 patches") {
  // 10,000 single-cell grids in a 1 x 1 x 10000 domain, value k + 1 in cell k: a ray along z
  // crosses every one of them; emission = Σ (k + 1)·dz exactly (integers, dz = 1e-4).
  const int n = 10000;
  amr::Hierarchy h;
  h.name = "test:column";
  h.fields = {"v"};
  h.prob_lo = {0, 0, 0};
  h.prob_hi = {1e-4, 1e-4, 1.0};
  amr::Level l0;
  l0.domain = {{0, 0, 0}, {0, 0, n - 1}};
  for (int k = 0; k < n; ++k)
    l0.grids.push_back({{{0, 0, k}, {0, 0, k}}, {}});
  h.levels = {l0};
  amr::validate(h);
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) { return std::floor(p[2] * 1e4) + 1.0; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  CHECK(tree.patches().size() >= static_cast<std::size_t>(n));
  const render::RayWalker walker(h, tree);
  for (const double dz : {1.0, -1.0}) {
    CAPTURE(dz);
    FrameDescription f;
    f.camera = Camera::orthographic({0.5e-4, 0.5e-4, 0.5}, {0, 0, dz}, {0, 1, 0}, 1e-4);
    f.width = f.height = 1;
    f.mode = RenderMode::Emission;
    {
      const auto r = render::render_cpu(h, tree, f, {.threads = 1});
      const double want = 0.5 * n * (n + 1.0) * 1e-4;
      CHECK(r.image.rgba[0] == doctest::Approx(want).epsilon(1e-10));
      CHECK(r.image.rgba[3] == doctest::Approx(1.0).epsilon(1e-12));
    }
    std::vector<render::PatchSegment> segs;
    walker.patches_along(CameraFrame(*f.camera, 1, 1).ray(0.5, 0.5), segs);
    CHECK(segs.size() == static_cast<std::size_t>(n));
    // A slightly oblique ray through the column: still analytic for a flat TF.
    f.camera = Camera::orthographic({0.5e-4, 0.5e-4, 0.5}, {1e-9, 2e-9, dz}, {0, 1, 0}, 1e-4);
    f.mode = RenderMode::Dvr;
    f.tf = flat_tf(1e-4, 0.0, 1e5);
    f.reference_length = 1e-4;
    const auto r = render::render_cpu(h, tree, f);
    CHECK(std::isfinite(r.image.rgba[3]));
    const double L =
        test::path_length(CameraFrame(*f.camera, 1, 1).ray(0.5, 0.5), h.prob_lo, h.prob_hi);
    CHECK(r.image.rgba[3] ==
          doctest::Approx(-std::expm1(L / 1e-4 * std::log1p(-1e-4))).epsilon(1e-9));
  }

  // Single-cell patches in 3D: a 4^3 level 0 as 64 one-cell grids under eight level-1 grids of
  // 2x2x2 cells (one refined coarse cell each); path lengths are analytic for every view.
  amr::Hierarchy g;
  g.name = "test:cells";
  g.fields = {"v"};
  amr::Level a0, a1;
  a0.domain = {{0, 0, 0}, {3, 3, 3}};
  a0.ratio_to_next = 2;
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x)
        a0.grids.push_back({{{x, y, z}, {x, y, z}}, {}});
  a1.domain = a0.domain.refine(2);
  for (int z = 2; z < 4; ++z)
    for (int y = 2; y < 4; ++y)
      for (int x = 2; x < 4; ++x)
        a1.grids.push_back({{{2 * x, 2 * y, 2 * z}, {2 * x + 1, 2 * y + 1, 2 * z + 1}}, {}});
  g.levels = {a0, a1};
  amr::validate(g);
  amr::fill_from_function(g, [](int, const amr::Vec3d&) { return 1.0; });
  const spatial::KdTree gt = spatial::KdTree::build(g);
  for (const auto& cam :
       {Camera::perspective({2.1, 1.7, 1.3}, {0.5, 0.5, 0.5}, {0, 0, 1}, 40.0),
        Camera::orthographic({0.5, 0.5, 0.5}, {0, 0, 1}, {0, 1, 0}, 1.2),
        Camera::perspective({0.5, 0.5, 0.5}, {0.9, 0.8, 0.1}, {0, 0, 1}, 120.0)}) {
    FrameDescription f;
    f.camera = cam;
    f.width = f.height = 15;
    f.mode = RenderMode::Emission;
    const auto r = render::render_cpu(g, gt, f, {.threads = 2});
    const CameraFrame cf(cam, f.width, f.height);
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        const double L = test::path_length(cf.ray(i + 0.5, j + 0.5), g.prob_lo, g.prob_hi);
        CHECK(r.image.pixel(i, j)[3] == doctest::Approx(L).epsilon(1e-12));
      }
  }
}

TEST_CASE("hard case 7: slice integration along a 10,000-patch column drops no crossing") {
  // Failed while plane-less crossings contributed nothing (1,334 of 10,000 crossings dropped along
  // +z, 858 along -z; 11-13 % of the integral lost): the planes of an axis view lie mathematically
  // ON the cell faces (spacing = cell edge, reference point = domain centre = a face), and rounding
  // puts some planes a few ulps before their face, leaving the next patch without a plane. Such a
  // crossing now gets one midpoint sample standing for all of it (crossing_samples).
  const int n = 10000;
  amr::Hierarchy h;
  h.name = "test:column";
  h.fields = {"v"};
  h.prob_hi = {1e-4, 1e-4, 1.0};
  amr::Level l0;
  l0.domain = {{0, 0, 0}, {0, 0, n - 1}};
  for (int k = 0; k < n; ++k)
    l0.grids.push_back({{{0, 0, k}, {0, 0, k}}, {}});
  h.levels = {l0};
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) { return std::floor(p[2] * 1e4) + 1.0; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  for (const double dz : {1.0, -1.0}) {
    CAPTURE(dz);
    FrameDescription f;
    f.camera = Camera::orthographic({0.5e-4, 0.5e-4, 0.5}, {0, 0, dz}, {0, 1, 0}, 1e-4);
    f.width = f.height = 1;
    f.mode = RenderMode::Emission;
    const auto r =
        render::render_cpu(h, tree, f, {.threads = 1, .integration = CpuIntegration::Slice});
    std::printf("hard case 7: column along %+.0f z: %lld plane-less crossings, alpha - 1 = %.2g\n",
                dz, static_cast<long long>(r.stats.crossing_samples), r.image.rgba[3] - 1.0);
    CHECK(r.image.rgba[3] == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(r.image.rgba[0] == doctest::Approx(0.5 * n * (n + 1.0) * 1e-4).epsilon(1e-10));
  }
}

// ---- hard case 8 (engine part): values a float16/float32 volume cannot hold ------------------

TEST_CASE("hard case 8: count_precision_clip counts what float16 and float32 volumes would turn "
          "into Inf or 0") {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> v = {0.0,
                                 1.0,
                                 -65504.0,
                                 65519.0,
                                 65520.0,
                                 -1e5,
                                 1e30,
                                 1e39,
                                 -1e300,
                                 1e-8,
                                 1e-46,
                                 6e-8,
                                 std::numeric_limits<double>::quiet_NaN(),
                                 inf};
  const auto h = render::count_precision_clip(v, true);
  CHECK(h.values == 14);
  CHECK(h.nonfinite == 2);
  // float16: 65520, -1e5, 1e30, 1e39, -1e300 overflow (65519 rounds down to 65504).
  CHECK(h.overflow == 5);
  // float16 smallest subnormal 2^-24 = 5.96e-8: 1e-8 and 1e-46 flush to 0, 6e-8 does not.
  CHECK(h.underflow == 2);
  CHECK(h.overflow_fraction() == doctest::Approx(5.0 / 14));
  const auto f = render::count_precision_clip(v, false);
  CHECK(f.overflow == 2);  // 1e39 and -1e300
  CHECK(f.underflow == 1); // 1e-46 < 2^-150
  CHECK(f.nonfinite == 2);
}

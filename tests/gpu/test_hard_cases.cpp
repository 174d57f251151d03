// Issue 7's hard cases on the Vulkan slicer (lavapipe, validation on), against analytic answers
// and the CPU renderer.
#include "gpu_fixture.hpp"
#include "support/render_oracles.hpp"

#include "amr/memory_source.hpp"
#include "amr/validate.hpp"
#include "gen/presets.hpp"
#include "render/cpu_renderer.hpp"
#include "render/opacity.hpp"
#include "render/ray_walker.hpp"
#include "render/stagnation.hpp"
#include "spatial/kd_tree.hpp"
#include "vk/slice_renderer.hpp"
#include "vk/volume.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

using amrvr::test::flat_tf;
using amrvr::test::GpuFixture;
using amrvr::test::path_length;
namespace avk = amrvr::vk;
namespace render = amrvr::render;
namespace amr = amrvr::amr;

namespace {

struct AlphaError {
  double max_abs = 0.0;    // over pixels, |A - analytic|
  double center_abs = 0.0; // the centre pixel
  bool finite = true;
};

AlphaError alpha_vs_analytic(const render::Image& img, const render::ResolvedFrame& rf,
                             const amr::Hierarchy& h, double sigma) {
  AlphaError e;
  const render::CameraFrame cf(*rf.desc.camera, img.width, img.height);
  for (int j = 0; j < img.height; ++j)
    for (int i = 0; i < img.width; ++i) {
      const double L = path_length(cf.ray(i + 0.5, j + 0.5), h.prob_lo, h.prob_hi);
      const double want = -std::expm1(-sigma * L);
      const double* px = img.pixel(i, j);
      for (int c = 0; c < 4; ++c)
        e.finite = e.finite && std::isfinite(px[c]);
      const double d = std::abs(px[3] - want);
      e.max_abs = std::max(e.max_abs, d);
      if (i == img.width / 2 && j == img.height / 2) e.center_abs = d;
    }
  return e;
}

// The slice runs (per patch crossing: its level's slice opacity and number of planes) along a
// ray, back to front: what predict_float16_stagnation takes.
std::vector<render::SliceRun> slice_runs(const amr::Hierarchy& h,
                                         const amrvr::spatial::KdTree& tree,
                                         const render::ResolvedFrame& rf, const render::Ray& ray,
                                         double alpha) {
  const render::RayWalker walker(h, tree);
  const render::CameraFrame cam(*rf.desc.camera, rf.desc.width, rf.desc.height);
  const auto planes = render::slice_planes(h, cam, rf.desc.samples_per_cell);
  std::vector<render::PatchSegment> segs;
  walker.patches_along(ray, segs);
  std::vector<render::SliceRun> runs;
  const double g = glm::dot(ray.dir, planes.normal);
  for (auto it = segs.rbegin(); it != segs.rend(); ++it) {
    const int level = tree.patches()[static_cast<std::size_t>(it->patch)].grid.level;
    const double delta = planes.spacing[static_cast<std::size_t>(level)];
    const double step = delta / g; // ray length between planes
    const auto n = static_cast<std::int64_t>(std::floor((it->t1 - it->t0) / step + 0.5));
    runs.push_back({render::corrected_opacity(alpha, step / rf.desc.reference_length), n});
  }
  return runs;
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture, "hard case 1 (GPU): deep constant medium within 2e-3 of analytic at "
                              "levels 0..15 (rgba32f, and rgba16f with the float16 remedy)") {
  // Failed at 1.6e-2 .. 4e-2 while patch crossings with no plane in them contributed nothing;
  // slice.frag now draws such a crossing as one midpoint sample on the patch's exit face (as the
  // CPU slice integration does), so the segments tile every ray.
  amr::Hierarchy h = amrvr::gen::make_preset("deep");
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.0; });
  const double alpha = 0.02;
  const auto& fine = h.levels.back().grids.front().box;
  const auto [flo, fhi] = h.world_bounds(h.finest_level(), fine);
  const render::Vec3 c = 0.5 * (flo + fhi);
  double worst = 0.0, raw_worst = 0.0;
  int remedied = 0;
  // At 1 sample per cell float16 only rounds here (~1.5e-3); at 32 its slices stall it.
  for (const double spc : {1.0, 32.0})
    for (const int level : {0, 3, 7, 11, 15}) {
      CAPTURE(spc);
      CAPTURE(level);
      render::FrameDescription fd;
      fd.width = fd.height = 24;
      fd.camera = render::Camera::perspective(c + render::Vec3{1.3, 0.9, 0.7}, c, {0, 0, 1}, 20.0);
      fd.tf = flat_tf(alpha);
      fd.max_level = level;
      fd.samples_per_cell = spc;
      const auto rf = render::resolve(fd, h);
      const auto tree = amrvr::spatial::KdTree::build(h, level);
      const double sigma = render::extinction(alpha, rf.desc.reference_length);
      avk::SliceRenderer gpu(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
      const auto e = alpha_vs_analytic(gpu.render(tree, rf), rf, h, sigma);
      CHECK(e.finite);
      CHECK(e.max_abs <= 2e-3);
      worst = std::max(worst, e.max_abs);
      // The default target, rgba16f with the float16 remedy: where the engine predicts that
      // float16 would miss 2e-3 it draws the frame into rgba32f, so the bound holds at every level;
      // rgba16f as asked (remedy off) is recorded, and must miss wherever the remedy was taken.
      avk::SliceRenderer g16(ctx(), h, {.target = avk::TargetFormat::Rgba16f});
      avk::SliceRenderer raw16(ctx(), h,
                               {.target = avk::TargetFormat::Rgba16f, .float16_remedy = false});
      avk::SliceRenderStats st;
      const auto e16 = alpha_vs_analytic(g16.render(tree, rf, &st), rf, h, sigma);
      const auto r16 = alpha_vs_analytic(raw16.render(tree, rf), rf, h, sigma);
      std::printf("hard case 1 (GPU): deep spc %g level %d: rgba32f %.2e, rgba16f raw %.2e, "
                  "rgba16f default %.2e "
                  "(predicted deficit %.2e, drawn into %s)\n",
                  spc, level, e.max_abs, r16.max_abs, e16.max_abs, st.float16_deficit,
                  avk::to_string(st.target));
      CHECK(st.float16_checked);
      CHECK(e16.max_abs <= 2e-3);
      if (st.float16_stagnates) {
        ++remedied;
        CHECK(r16.max_abs > 2e-3);
      }
      raw_worst = std::max(raw_worst, r16.max_abs);
    }
  std::printf("hard case 1 (GPU): deep constant medium rgba32f worst |A - analytic| %.2e; rgba16f "
              "raw worst %.2e, "
              "remedy taken in %d of 10 frames\n",
              worst, raw_worst, remedied);
  CHECK(raw_worst > 2e-3); // rgba16f alone fails the case somewhere: the remedy is needed
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "hard case 1 (GPU): rgba16f stagnates where predicted, the remedy (rgba32f) passes") {
  // One grid, 16 cells deep, 256 slices per cell: slices of a ~ 1.2e-4 stall an rgba16f target
  // long before the exact opacity (~0.39) is reached. The predictor, fed the centre ray's slice
  // runs, must say "stagnates", the rgba16f centre pixel must fall short of the rgba32f one by
  // the predicted deficit (±25 %), and rgba32f must be within 2e-3 of analytic. At 1 slice per
  // cell neither is flagged and float16 only rounds (≤ 2e-3 from rgba32f).
  amr::Hierarchy h;
  h.name = "test:slab";
  h.fields = {"v"};
  h.prob_lo = {0, 0, 0};
  h.prob_hi = {1, 1, 1};
  amr::Level l0;
  l0.domain = {{0, 0, 0}, {15, 15, 15}};
  l0.grids = {{l0.domain, {}}};
  h.levels = {l0};
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.0; });
  const auto tree = amrvr::spatial::KdTree::build(h);
  const double alpha = 0.03;
  for (const double spc : {1.0, 256.0}) {
    CAPTURE(spc);
    render::FrameDescription fd;
    fd.width = fd.height = 16;
    fd.camera = render::Camera::orthographic({0.5, 0.5, 0.5}, {0.1, 0.15, 1.0}, {0, 1, 0}, 0.6);
    fd.tf = flat_tf(alpha);
    fd.samples_per_cell = spc;
    const auto rf = render::resolve(fd, h);
    const double sigma = render::extinction(alpha, rf.desc.reference_length);
    const render::CameraFrame cf(*rf.desc.camera, fd.width, fd.height);
    const auto runs =
        slice_runs(h, tree, rf, cf.ray(fd.width / 2 + 0.5, fd.height / 2 + 0.5), alpha);
    const auto pred = render::predict_float16_stagnation(runs);
    // The engine's per-frame check (TF maximum opacity per patch, 17 sample rays) agrees.
    const auto frame = render::predict_frame_float16_stagnation(h, tree, rf);
    CHECK(frame.stagnates == pred.stagnates);
    CHECK(frame.worst_deficit >= pred.accumulation.deficit * (1 - 1e-9));
    avk::SliceRenderer g16(ctx(), h,
                           {.target = avk::TargetFormat::Rgba16f, .float16_remedy = false});
    avk::SliceRenderer g32(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
    avk::SliceRenderer gauto(ctx(), h,
                             {.target = avk::TargetFormat::Rgba16f}); // the default remedy
    const auto i16 = g16.render(tree, rf), i32 = g32.render(tree, rf);
    avk::SliceRenderStats st;
    const auto iauto = gauto.render(tree, rf, &st);
    // The remedy is taken exactly when predicted, and then gives the rgba32f image.
    CHECK(st.float16_stagnates == frame.stagnates);
    CHECK(st.target == (frame.stagnates ? avk::TargetFormat::Rgba32f : avk::TargetFormat::Rgba16f));
    CHECK(iauto.rgba == (frame.stagnates ? i32.rgba : i16.rgba));
    CHECK(alpha_vs_analytic(iauto, rf, h, sigma).max_abs <= 2e-3);
    const double a16 = i16.pixel(fd.width / 2, fd.height / 2)[3],
                 a32 = i32.pixel(fd.width / 2, fd.height / 2)[3];
    const auto e32 = alpha_vs_analytic(i32, rf, h, sigma);
    std::printf(
        "hard case 1 (GPU): spc %g: predicted float16 deficit %.3e (stagnates %d, round toward "
        "zero; "
        "%.3e to nearest), rgba32f - rgba16f at the centre %.3e, rgba32f vs analytic %.2e\n",
        spc, pred.accumulation.deficit, pred.stagnates ? 1 : 0,
        render::simulate_float16_alpha(runs, render::HalfRounding::NearestEven).deficit, a32 - a16,
        e32.center_abs);
    CHECK(pred.stagnates == (spc > 1.0));
    CHECK((a32 - a16 > 2e-3) == pred.stagnates);
    if (pred.stagnates) {
      CHECK(a32 - a16 == doctest::Approx(pred.accumulation.deficit).epsilon(0.25));
      CHECK(e32.center_abs <= 2e-3);
    }
  }
}

namespace {

// Worst relative alpha error of the slicer (rgba32f) against CPU slice over `constant`.
void check_opacity_on_device(avk::Context& ctx, std::initializer_list<double> alphas) {
  // Tests opacity.glsl's log1p_/expm1_ on the device's own log/exp (Vulkan allows log an absolute
  // error of 2^-21 on [0.5, 2], which for log(1 - 1e-6) would be a 50 % error without care),
  // against the CPU slice integration (same samples and segments, double precision).
  amr::Hierarchy h = amrvr::gen::make_preset("constant");
  const auto tree = amrvr::spatial::KdTree::build(h);
  for (const double alpha : alphas) {
    CAPTURE(alpha);
    render::FrameDescription fd;
    fd.width = fd.height = 24;
    fd.tf = flat_tf(alpha);
    fd.samples_per_cell = 2.0;
    const auto rf = render::resolve(fd, h);
    avk::SliceRenderer gpu(ctx, h, {.target = avk::TargetFormat::Rgba32f});
    const auto img = gpu.render(tree, rf);
    const auto cpu = render::render_cpu(
        h, tree, rf, {.threads = 2, .integration = render::CpuIntegration::Slice});
    double worst = 0.0;
    int n = 0;
    for (int j = 0; j < fd.height; ++j)
      for (int i = 0; i < fd.width; ++i) {
        const double want = cpu.image.pixel(i, j)[3];
        if (!(want > 0.0)) continue;
        ++n;
        worst = std::max(worst, std::abs(img.pixel(i, j)[3] - want) / want);
      }
    std::printf("hard case 2 (GPU): alpha %.0e per ref, rgba32f vs CPU slice worst relative error "
                "%.2e (%d pixels)\n",
                alpha, worst, n);
    CHECK(n > 100);
    CHECK(worst <= 1e-3);
  }
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture, "hard case 2 (GPU): opacities 0.5 and 1 - 1e-5 per reference match "
                              "CPU slice to 1e-3 relative") {
  check_opacity_on_device(ctx(), {0.5, 1.0 - 1e-5});
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "hard case 2 (GPU): opacities 1e-6 and 1e-4 per reference match CPU slice to 1e-3 relative") {
  // Failed on lavapipe with Goldberg's log(u)·x/(u - 1) for log1p (0.41 relative at 1e-6): that
  // is exact only with a correctly rounded log near 1, and Vulkan allows log an absolute error of
  // 2^-21 on [0.5, 2]. opacity.glsl now uses series for small arguments.
  check_opacity_on_device(ctx(), {1e-6, 1e-4});
}

namespace {

amr::Hierarchy nan_small() {
  amr::Hierarchy h = amrvr::gen::make_preset("small");
  // NaN and Inf cells in corner regions: transparent on both renderers.
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) {
    if (p[0] > 0.8 && p[1] > 0.8) return std::numeric_limits<double>::quiet_NaN();
    if (p[0] < 0.1 && p[2] < 0.1) return std::numeric_limits<double>::infinity();
    return 1.0 + std::sin(6 * p[0]) * std::cos(5 * p[1]) + p[2];
  });
  return h;
}

std::vector<std::pair<std::string, render::Camera>> hard_views(const amr::Hierarchy& h,
                                                               const amrvr::spatial::KdTree& tree) {
  const render::RayWalker walker(h, tree);
  const render::Vec3 c{0.5, 0.5, 0.5};
  std::vector<std::pair<std::string, render::Camera>> views = {
      {"main diagonal", render::Camera::orthographic(c, {1, 1, 1}, {0, 0, 1}, 1.8)},
      {"grazing", render::Camera::orthographic(c, {1, 0.3, 1e-4}, {0, 0, 1}, 1.5)},
  };
  for (const auto& node : tree.nodes()) {
    if (node.axis < 0) continue;
    render::Vec3 eye{0.41, 0.37, 0.53};
    eye[node.axis] = walker.fine_to_world(node.axis, node.split);
    views.push_back(
        {"eye on a split plane",
         render::Camera::perspective(eye, eye + render::Vec3{0.2, 0.5, -0.3}, {0, 0, 1}, 120.0)});
    break;
  }
  return views;
}

struct ViewError {
  double vs_slice = 0.0; // max abs, premultiplied RGBA, against CPU slice (the same samples)
  double vs_exact = 0.0; // max abs against the exact CPU renderer (what a user would call error)
  double peak = 0.0;
  int ties = 0; // pixels whose CPU value depends on the side of a face the ray lies on
  bool finite = true;
};

// The slicer (rgba32f) against the CPU renderer for one view. A pixel whose ray lies IN a patch
// face (an axis view puts pixel centres on cell faces wherever the pixel grid meets them) samples
// the field exactly on a discontinuity, where the GPU's float32 and the CPU's float64 pixel
// positions may round to different sides, and both answers are right. So an orthographic view is
// also rendered on the CPU with its view plane moved by ±1e-9 of its width along right and up
// (both one-sided limits, every combination), and each pixel is compared with the nearest of
// those images; a pixel off every face gets one value from all of them, so nothing else is
// excused. `ties` counts the pixels where they differ (by > 1e-4).
ViewError view_error(avk::Context& ctx, const amr::Hierarchy& h, const amrvr::spatial::KdTree& tree,
                     const render::Camera& cam) {
  const auto range = render::field_range(h, 0);
  render::FrameDescription fd;
  fd.width = fd.height = 48;
  fd.camera = cam;
  fd.tf =
      render::TransferFunction::preset("magma", range.min, range.max, render::TfScale::Linear, 0.4);
  const auto rf = render::resolve(fd, h);
  avk::SliceRenderer gpu(ctx, h, {.target = avk::TargetFormat::Rgba32f});
  const auto g = gpu.render(tree, rf);
  std::vector<render::Image> slice, exact;
  const render::CameraFrame cf(cam, fd.width, fd.height);
  const bool ortho = cam.projection == render::Projection::Orthographic;
  const double eps = 1e-9 * cam.width;
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy) {
      if (!ortho && (sx != 0 || sy != 0)) continue;
      render::FrameDescription fs = fd;
      fs.camera->center = cam.center + (eps * sx) * cf.right() + (eps * sy) * cf.true_up();
      const auto rs = render::resolve(fs, h);
      slice.push_back(render::render_cpu(
                          h, tree, rs, {.threads = 2, .integration = render::CpuIntegration::Slice})
                          .image);
      exact.push_back(render::render_cpu(
                          h, tree, rs, {.threads = 2, .integration = render::CpuIntegration::Exact})
                          .image);
    }
  ViewError e;
  for (std::size_t px = 0; px < g.rgba.size() / 4; ++px) {
    auto nearest = [&](const std::vector<render::Image>& refs, double& spread) {
      double best = HUGE_VAL, lo = HUGE_VAL, hi = -HUGE_VAL;
      for (const auto& r : refs) {
        double d = 0.0;
        for (int c = 0; c < 4; ++c)
          d = std::max(d, std::abs(g.rgba[4 * px + c] - r.rgba[4 * px + c]));
        best = std::min(best, d);
        lo = std::min(lo, r.rgba[4 * px + 3]);
        hi = std::max(hi, r.rgba[4 * px + 3]);
      }
      spread = hi - lo;
      return best;
    };
    double spread = 0.0, unused = 0.0;
    e.vs_slice = std::max(e.vs_slice, nearest(slice, spread));
    e.vs_exact = std::max(e.vs_exact, nearest(exact, unused));
    if (spread > 1e-4) ++e.ties;
    for (int c = 0; c < 4; ++c) {
      e.finite = e.finite && std::isfinite(g.rgba[4 * px + c]);
      e.peak = std::max(e.peak, slice[0].rgba[4 * px + c]);
    }
  }
  return e;
}

// The bound "an oblique view" sets: the slicer's worst error against the exact CPU renderer over
// the documented default view and the main diagonal of the same data and image size.
double oblique_bound(avk::Context& ctx, const amr::Hierarchy& h,
                     const amrvr::spatial::KdTree& tree) {
  double bound = 0.0;
  for (const auto& cam :
       {render::Camera::orthographic({0.5, 0.5, 0.5}, {-1, -0.8, -0.6}, {0, 0, 1}, 1.2),
        render::Camera::orthographic({0.5, 0.5, 0.5}, {1, 1, 1}, {0, 0, 1}, 1.2)}) {
    const auto e = view_error(ctx, h, tree, cam);
    CHECK(e.vs_slice <= 1e-4);
    bound = std::max(bound, e.vs_exact);
  }
  std::printf("hard case 3 (GPU): oblique views: slicer vs exact CPU max abs %.2e (the bound for "
              "the hard views)\n",
              bound);
  return bound;
}

} // namespace

TEST_CASE_FIXTURE(
    GpuFixture,
    "hard cases 3-5 (GPU): diagonal and grazing views, an eye on a split plane, NaN/Inf cells") {
  const auto h = nan_small();
  const auto tree = amrvr::spatial::KdTree::build(h);
  for (const auto& [name, cam] : hard_views(h, tree)) {
    CAPTURE(name);
    const auto e = view_error(ctx(), h, tree, cam);
    std::printf("hard cases 3-5 (GPU): %s: max abs vs CPU slice %.2e, vs exact %.2e (peak %.2f, %d "
                "face ties)\n",
                name.c_str(), e.vs_slice, e.vs_exact, e.peak, e.ties);
    CHECK(e.finite);
    CHECK(e.peak > 0.05);
    CHECK(e.vs_slice <= 1e-4); // the oblique-view bound of test_slicer.cpp for rgba32f
  }
}

TEST_CASE_FIXTURE(GpuFixture, "hard case 3 (GPU): views exactly along an axis match CPU slice to "
                              "1e-4, pixel rays in patch faces included") {
  // Until this test compared each pixel with only one CPU image, these views failed at 0.12
  // (columns and rows of pixels whose rays lie exactly in patch faces: centred 48-pixel images of
  // width 1.2 put pixel centres on every 1/16 and 1/32). The same views with the image shifted
  // off the faces matched to 6e-7, and slices coinciding with cell faces were never the problem.
  const auto h = nan_small();
  const auto tree = amrvr::spatial::KdTree::build(h);
  int ties = 0;
  for (const render::Vec3 c : {render::Vec3{0.5, 0.5, 0.5}, render::Vec3{0.5013, 0.5017, 0.5011}}) {
    const bool on_faces = c[0] == 0.5;
    for (const auto& [name, cam] : std::vector<std::pair<std::string, render::Camera>>{
             {"along +x", render::Camera::orthographic(c, {1, 0, 0}, {0, 0, 1}, 1.2)},
             {"along -y", render::Camera::orthographic(c, {0, -1, 0}, {0, 0, 1}, 1.2)},
             {"along -z", render::Camera::orthographic(c, {0, 0, -1}, {0, 1, 0}, 1.2)}}) {
      CAPTURE(name);
      CAPTURE(on_faces);
      const auto e = view_error(ctx(), h, tree, cam);
      std::printf(
          "hard case 3 (GPU): %s, pixel centres %s faces: max abs vs CPU slice %.2e, vs exact %.2e "
          "(%d face ties)\n",
          name.c_str(), on_faces ? "on" : "off", e.vs_slice, e.vs_exact, e.ties);
      CHECK(e.finite);
      CHECK(e.peak > 0.05);
      CHECK(e.vs_slice <= 1e-4); // no seam: no missing or doubled slice anywhere
      if (on_faces)
        ties += e.ties;
      else
        CHECK(e.ties == 0);
    }
  }
  CHECK(ties > 0); // the face-tie pixels are really there
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "hard case 3 (GPU): views 1e-6 rad off an axis stay within the oblique views' error") {
  // 1e-6 rad off an axis, the slice planes lie within ~5e-7 of cell faces across the domain: the
  // GPU decides in float32 (pixel positions carry ~1e-7 of rounding) on which side of a face a
  // sample falls, the CPU in float64, so samples next to faces may take the neighbouring cell's
  // value (measured 6e-3 .. 1.4e-2 against CPU slice). Neither is the exact answer; against the
  // exact renderer the error must stay within what an oblique view of the same data has.
  const auto h = nan_small();
  const auto tree = amrvr::spatial::KdTree::build(h);
  // Measured 0.15 on this data (its NaN/Inf corners are where slices and exact segments differ
  // most); the views below measured 0.03 .. 0.04.
  const double bound = oblique_bound(ctx(), h, tree);
  CHECK(bound > 0.0);
  const render::Vec3 c{0.5, 0.5, 0.5};
  for (const auto& [name, cam] : std::vector<std::pair<std::string, render::Camera>>{
           {"1e-6 rad off +y", render::Camera::orthographic(c, {1e-6, 1, 0}, {0, 0, 1}, 1.2)},
           {"1e-6 rad off +x", render::Camera::orthographic(c, {1, 1e-6, 0}, {0, 0, 1}, 1.2)},
           {"1e-6 rad off -z",
            render::Camera::orthographic(c, {1e-6, -1e-6, -1}, {0, 1, 0}, 1.2)}}) {
    CAPTURE(name);
    const auto e = view_error(ctx(), h, tree, cam);
    std::printf("hard case 3 (GPU): %s: max abs vs exact %.2e (bound %.2e), vs CPU slice %.2e (%d "
                "face ties)\n",
                name.c_str(), e.vs_exact, bound, e.vs_slice, e.ties);
    CHECK(e.finite);
    CHECK(e.peak > 0.05);
    CHECK(e.vs_exact <= bound);
  }
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "hard case 6 (GPU): prob_lo at 1e6 with 1e-3 cells matches the origin within 1e-4") {
  // Needs slice.frag to compute sample positions relative to the patch: with the world origin at
  // 1e6 a float32 world position has a resolution of 0.06, 60 cells.
  auto make = [](const render::Vec3& origin) {
    amr::Hierarchy h = amrvr::gen::make_preset("small");
    const render::Vec3 size = 1e-3 * (h.prob_hi - h.prob_lo);
    h.prob_lo = origin;
    h.prob_hi = origin + size;
    amr::fill_from_function(h, [origin](int, const amr::Vec3d& p) {
      const render::Vec3 q = 1e3 * (p - origin);
      return std::exp(-4.0 * ((q[0] - 0.5) * (q[0] - 0.5) + (q[1] - 0.4) * (q[1] - 0.4) +
                              (q[2] - 0.6) * (q[2] - 0.6)));
    });
    return h;
  };
  const render::Vec3 far{1e6, 1e6, -1e6}, zero{0, 0, 0};
  const amr::Hierarchy a = make(zero), b = make(far);
  const auto ta = amrvr::spatial::KdTree::build(a), tb = amrvr::spatial::KdTree::build(b);
  render::FrameDescription fd;
  fd.width = fd.height = 32;
  fd.tf = render::TransferFunction::preset("coolwarm", 0.0, 1.0, render::TfScale::Linear, 0.5);
  const render::Vec3 eye{2.2e-3, 1.9e-3, 1.6e-3}, look{0.5e-3, 0.5e-3, 0.5e-3};
  fd.camera = render::Camera::perspective(zero + eye, zero + look, {0, 0, 1}, 35.0);
  const auto rfa = render::resolve(fd, a);
  fd.camera = render::Camera::perspective(far + eye, far + look, {0, 0, 1}, 35.0);
  const auto rfb = render::resolve(fd, b);
  avk::SliceRenderer ga(ctx(), a, {.target = avk::TargetFormat::Rgba32f});
  avk::SliceRenderer gb(ctx(), b, {.target = avk::TargetFormat::Rgba32f});
  const auto ia = ga.render(ta, rfa), ib = gb.render(tb, rfb);
  double max_diff = 0.0, total = 0.0;
  for (std::size_t i = 0; i < ia.rgba.size(); ++i) {
    max_diff = std::max(max_diff, std::abs(ia.rgba[i] - ib.rgba[i]));
    total += ia.rgba[i];
  }
  std::printf("hard case 6 (GPU): origin vs 1e6: max abs difference %.2e (image total %.1f)\n",
              max_diff, total);
  CHECK(total > 1.0);
  CHECK(max_diff <= 1e-4);
}

TEST_CASE("hard case 8 (GPU upload): float64 data beyond float16 range is clamped and counted, "
          "never Inf") {
  // volume_texels clamps finite values to ±65504 for float16 images (a bare float_to_half would
  // turn |v| >= 65520 into ±Inf, which slice.frag discards: cells vanishing without a word);
  // GridResidency counts them with render::count_precision_clip and `render` warns with the
  // clipped fraction.
  const amr::Box grid{{0, 0, 0}, {3, 1, 0}};
  const std::vector<double> values = {1.0, 7e4, -1e6, 65504.0, 2.0, 1e300, 0.5, 3.0};
  const auto clip = render::count_precision_clip(values, true);
  CHECK(clip.overflow == 3);
  CHECK(clip.overflow_fraction() == doctest::Approx(3.0 / 8));
  const auto texels = avk::volume_texels(grid, values, grid, avk::VolumePrecision::Float16);
  std::vector<float> back(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::uint16_t hbits = 0;
    std::memcpy(&hbits, texels.data() + 2 * i, 2);
    back[i] = amrvr::half_to_float(hbits);
  }
  CHECK(back[1] == 65504.0f);
  CHECK(back[2] == -65504.0f);
  CHECK(back[3] == 65504.0f);
  CHECK(back[5] == 65504.0f);
  CHECK(back[6] == 0.5f);
  // float32 images: 1e300 clamps to FLT_MAX (a plain cast would be undefined behaviour).
  const auto t32 = avk::volume_texels(grid, values, grid, avk::VolumePrecision::Float32);
  float f5 = 0.0f;
  std::memcpy(&f5, t32.data() + 4 * 5, 4);
  CHECK(f5 == std::numeric_limits<float>::max());
  CHECK(render::count_precision_clip(values, false).overflow == 1);
}

// Issue 17, part 2: where a slice fragment samples and what it integrates. Each fragment samples
// at the midpoint of its own ray segment, so along an axis (every plane on a cell face) nearest
// sampling at 1 sample per cell is the exact integral; segments Cells integrates each fragment's
// segment over the cells it crosses, so the slicer equals the exact CPU renderer in any view.
// Both against the exact CPU renderer, rgba32f, lavapipe with validation.
#include "gpu_fixture.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "render/cpu_renderer.hpp"
#include "spatial/kd_tree.hpp"
#include "vk/slice_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;
namespace render = amrvr::render;

namespace {

struct Error {
  double max_abs = 0.0; // over every channel
  double peak = 0.0;    // largest channel value of the exact image
};

Error slicer_vs_exact(avk::Context& ctx, const amrvr::amr::Hierarchy& h,
                      const render::FrameDescription& fd, avk::SliceSegments segments) {
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx, h, {.target = avk::TargetFormat::Rgba32f, .segments = segments});
  const render::Image g = gpu.render(tree, rf);
  const render::Image e = render::render_cpu(h, tree, rf, {.threads = 2}).image;
  REQUIRE(g.rgba.size() == e.rgba.size());
  Error err;
  for (std::size_t i = 0; i < e.rgba.size(); ++i) {
    err.max_abs = std::max(err.max_abs, std::abs(g.rgba[i] - e.rgba[i]));
    err.peak = std::max(err.peak, std::abs(e.rgba[i]));
  }
  return err;
}

// Pixel centres off every cell face of `small` (cells of 1/16, 1/32, 1/64 over [0, 1]³): 40
// pixels over width 1 from a centre moved by 0.3 and 0.2 pixels puts them at (i + 0.8) / 40 and
// (j + 0.7) / 40, never a multiple of 1/64. A ray lying in a face would sample the field on its
// discontinuity, where float32 and float64 may round to different sides (docs/numerics.md, 3).
render::Camera axis_view(const render::Vec3& dir, const render::Vec3& up) {
  const render::Vec3 shift = (0.3 / 40.0) * glm::cross(dir, up) + (0.2 / 40.0) * up;
  return render::Camera::orthographic(render::Vec3{0.5, 0.5, 0.5} + shift, dir, up, 1.0, 1.0);
}

const std::vector<std::pair<std::string, render::Camera>>& axis_views() {
  static const std::vector<std::pair<std::string, render::Camera>> views{
      {"along -z", axis_view({0, 0, -1}, {0, 1, 0})},
      {"along +z", axis_view({0, 0, 1}, {0, 1, 0})},
      {"along +x", axis_view({1, 0, 0}, {0, 0, 1})},
      {"along -y", axis_view({0, -1, 0}, {0, 0, 1})}};
  return views;
}

render::FrameDescription frame(const render::Camera& cam, render::RenderMode mode) {
  render::FrameDescription fd;
  fd.width = fd.height = 40;
  fd.camera = cam;
  fd.mode = mode;
  return fd;
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture, "slicer: along an axis, raw emission sampled at segment midpoints is "
                              "the exact integral within 1e-4 (rgba32f, 1 sample per cell)") {
  // Before issue 17 each fragment sampled at its plane, on a cell face: the cell before its
  // segment, a left Riemann sum (up to 3.1 % of the peak along -z).
  const auto h = amrvr::gen::make_preset("small");
  for (const auto& [name, cam] : axis_views()) {
    CAPTURE(name);
    const Error e = slicer_vs_exact(ctx(), h, frame(cam, render::RenderMode::Emission),
                                    avk::SliceSegments::Exact);
    std::printf(
        "slicer exact segments, raw emission %s: max abs %.2e of peak %.3g (relative %.2e)\n",
        name.c_str(), e.max_abs, e.peak, e.max_abs / e.peak);
    CHECK(e.peak > 0.5);
    CHECK(e.max_abs / e.peak <= 1e-4);
  }
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: segments cells equals the exact CPU renderer to float32 "
                              "rounding in dvr, emission and mip, oblique and along axes") {
  const auto h = amrvr::gen::make_preset("small");
  std::vector<std::pair<std::string, render::Camera>> views = axis_views();
  views.emplace_back("oblique perspective",
                     render::Camera::default_view(h.prob_lo, h.prob_hi, 40, 40));
  views.emplace_back("eye inside", render::Camera::perspective({0.43, 0.61, 0.52}, {0.9, 0.2, 0.3},
                                                               {0, 0, 1}, 70.0));
  for (const auto& [name, cam] : views) {
    for (const auto mode :
         {render::RenderMode::Dvr, render::RenderMode::Emission, render::RenderMode::Mip}) {
      for (const bool with_tf : {true, false}) {
        if (mode == render::RenderMode::Dvr && !with_tf) continue; // dvr always has a TF
        CAPTURE(name);
        CAPTURE(render::to_string(mode));
        CAPTURE(with_tf);
        render::FrameDescription fd = frame(cam, mode);
        if (with_tf && mode != render::RenderMode::Dvr)
          fd.tf =
              render::TransferFunction::preset("viridis", 1.0, 4.0, render::TfScale::Linear, 0.3);
        const Error cells = slicer_vs_exact(ctx(), h, fd, avk::SliceSegments::Cells);
        const Error mid = slicer_vs_exact(ctx(), h, fd, avk::SliceSegments::Exact);
        std::printf("slicer %s %s%s: cells max abs %.2e, exact segments %.2e (peak %.3g)\n",
                    name.c_str(), render::to_string(mode), with_tf ? "" : " raw", cells.max_abs,
                    mid.max_abs, cells.peak);
        CHECK(cells.peak > 0.05);
        // float32 positions and faces (~1e-7 of the ray parameter) and float32 blending: a few
        // 1e-6 of the peak; a cell missed or taken twice would cost ~1e-2.
        CHECK(cells.max_abs / std::max(1.0, cells.peak) <= 1e-5);
        if (mode != render::RenderMode::Mip && name == "oblique perspective")
          CHECK(mid.max_abs > 100.0 * cells.max_abs); // the walk is what makes it exact
      }
    }
  }
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: segments cells with linear sampling is refused") {
  const auto h = amrvr::gen::make_preset("small");
  auto fd = frame(axis_views()[0].second, render::RenderMode::Emission);
  fd.sampling = render::Sampling::Linear;
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx(), h, {.segments = avk::SliceSegments::Cells});
  CHECK_THROWS_WITH_AS((void)gpu.render(tree, rf),
                       doctest::Contains("segments cells integrates nearest sampling"),
                       amrvr::DataError);
}

namespace {

// How much closer preintegration must come (RMS), measured on lavapipe: see the test's output.
constexpr double kPreintegrationGain = 3.0;

// Issue 17, part 4: a TF that is zero except a narrow peak (2 % of the range at v = 2 on
// `small`'s 1..4): point samples at 1 per cell hit or miss it by chance (slicing rings).
render::TransferFunction narrow_peak() {
  return render::TransferFunction({{0.0, {0, 0, 0, 0}},
                                   {0.323, {1.0, 0.8, 0.3, 0.0}},
                                   {0.333, {1.0, 0.8, 0.3, 0.8}},
                                   {0.343, {1.0, 0.8, 0.3, 0.0}},
                                   {1.0, {0, 0, 0, 0}}},
                                  1.0, 4.0, render::TfScale::Linear);
}

// RMS over every channel of the slicer's image against the exact CPU renderer with 64 linear
// sub-steps per cell (the integral the slicer's 1 sample per cell approximates).
double rms_vs_substepped(avk::Context& ctx, const amrvr::amr::Hierarchy& h,
                         const render::FrameDescription& fd, avk::SliceSegments segments,
                         double* peak) {
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx, h, {.target = avk::TargetFormat::Rgba32f, .segments = segments});
  const render::Image g = gpu.render(tree, rf);
  const render::Image e =
      render::render_cpu(h, tree, rf, {.threads = 2, .linear_steps_per_cell = 64}).image;
  REQUIRE(g.rgba.size() == e.rgba.size());
  double sum = 0.0;
  *peak = 0.0;
  for (std::size_t i = 0; i < e.rgba.size(); ++i) {
    sum += (g.rgba[i] - e.rgba[i]) * (g.rgba[i] - e.rgba[i]);
    *peak = std::max(*peak, std::abs(e.rgba[i]));
  }
  return std::sqrt(sum / static_cast<double>(e.rgba.size()));
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture, "slicer: segments preintegrated under a narrow TF peak comes closer "
                              "to the exact integral than midpoint samples (linear, 1 per cell)") {
  const auto h = amrvr::gen::make_preset("small");
  for (const auto mode : {render::RenderMode::Dvr, render::RenderMode::Emission}) {
    CAPTURE(render::to_string(mode));
    render::FrameDescription fd =
        frame(render::Camera::default_view(h.prob_lo, h.prob_hi, 48, 48), mode);
    fd.width = fd.height = 48;
    fd.sampling = render::Sampling::Linear;
    fd.tf = narrow_peak();
    double peak = 0.0;
    const double plain = rms_vs_substepped(ctx(), h, fd, avk::SliceSegments::Exact, &peak);
    const double pre = rms_vs_substepped(ctx(), h, fd, avk::SliceSegments::Preintegrated, &peak);
    std::printf("slicer %s, narrow TF peak, linear, 1 sample per cell: RMS / peak %.2e midpoint, "
                "%.2e preintegrated (%.1fx)\n",
                render::to_string(mode), plain / peak, pre / peak, plain / pre);
    CHECK(peak > 0.05);
    CHECK(pre * kPreintegrationGain < plain);
  }
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: segments preintegrated needs linear sampling and dvr or "
                              "emission") {
  const auto h = amrvr::gen::make_preset("small");
  avk::SliceRenderer gpu(ctx(), h, {.segments = avk::SliceSegments::Preintegrated});
  auto fd = frame(axis_views()[0].second, render::RenderMode::Emission);
  const auto tree = amrvr::spatial::KdTree::build(h, -1);
  CHECK_THROWS_WITH_AS((void)gpu.render(tree, render::resolve(fd, h)),
                       doctest::Contains("segments preintegrated integrates linear sampling"),
                       amrvr::DataError);
  fd.sampling = render::Sampling::Linear;
  fd.mode = render::RenderMode::Mip;
  CHECK_THROWS_WITH_AS((void)gpu.render(tree, render::resolve(fd, h)),
                       doctest::Contains("segments preintegrated integrates dvr and emission"),
                       amrvr::DataError);
}

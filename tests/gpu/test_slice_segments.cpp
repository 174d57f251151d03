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

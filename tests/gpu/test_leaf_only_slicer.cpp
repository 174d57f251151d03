// The Vulkan slicer on a leaf-only hierarchy (issue 18): the image of the leaf-only blocks equals
// that of their nested equivalent, and the CPU slice integration's, for dvr and emission.
#include "gpu_fixture.hpp"

#include "render/cpu_renderer.hpp"
#include "spatial/kd_tree.hpp"
#include "support/image_compare.hpp"
#include "support/leaf_only_hierarchy.hpp"
#include "vk/slice_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;
namespace amr = amrvr::amr;
namespace render = amrvr::render;

TEST_CASE_FIXTURE(GpuFixture, "slicer: a leaf-only hierarchy draws what its nested equivalent "
                              "draws") {
  const amr::Hierarchy nested = amrvr::test::block_hierarchy(amr::HierarchyKind::Nested);
  const amr::Hierarchy leaf = amrvr::test::block_hierarchy(amr::HierarchyKind::LeafOnly);
  for (const auto mode : {render::RenderMode::Dvr, render::RenderMode::Emission}) {
    render::FrameDescription fd;
    fd.width = 40;
    fd.height = 30;
    fd.mode = mode;
    fd.samples_per_cell = 2.0;
    fd.camera = render::Camera::perspective({3.0, 2.6, 4.1}, {0.0, 1.0, 1.5}, {0, 0, 1}, 40.0);
    if (mode == render::RenderMode::Dvr)
      fd.tf = render::TransferFunction::preset("viridis", 0.0, 2.0);
    const auto rn = render::resolve(fd, nested);
    const auto rl = render::resolve(fd, leaf);
    const auto tn = amrvr::spatial::KdTree::build(nested, rn.max_level);
    const auto tl = amrvr::spatial::KdTree::build(leaf, rl.max_level);
    avk::SliceRenderer gn(ctx(), nested, {.target = avk::TargetFormat::Rgba32f});
    avk::SliceRenderer gl(ctx(), leaf, {.target = avk::TargetFormat::Rgba32f});
    const render::Image a = gn.render(tn, rn);
    const render::Image b = gl.render(tl, rl);
    const auto cpu = render::render_cpu(
        leaf, tl, rl.desc, {.threads = 2, .integration = render::CpuIntegration::Slice});
    double peak = 0.0;
    for (const double v : cpu.image.rgba)
      peak = std::max(peak, v);
    CHECK(peak > 0.05);
    const double same = amrvr::test::image_max_abs_diff(a, b),
                 vs_cpu = amrvr::test::image_max_abs_diff(b, cpu.image);
    std::printf("slicer leaf-only %s: vs nested max abs %.3g, vs CPU slice %.3g (peak %.3g)\n",
                render::to_string(mode), same, vs_cpu, peak);
    CHECK(same == 0.0); // the same patches and samples, composited in the same order
    CHECK(vs_cpu <= 2e-4 * peak);
  }
}

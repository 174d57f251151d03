// Issue 17, part 1, on the slicer: grid images carry the ghost layer (amr::GhostFiller), so
// linear sampling is continuous across grids and levels and raw emission of a linear field
// integrates exactly, with whole and with split grid images; nearest frames upload no ghost
// layer and draw what they drew before. rgba32f, lavapipe with validation.
#include "gpu_fixture.hpp"
#include "support/linear_field.hpp"
#include "support/render_oracles.hpp"

#include "amr/ghost_layer.hpp"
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
namespace amr = amrvr::amr;
namespace test = amrvr::test;

namespace {

render::FrameDescription emission_frame(const amr::Hierarchy& h, const render::Camera& cam,
                                        render::Sampling sampling) {
  render::FrameDescription fd;
  fd.width = fd.height = 48;
  fd.camera = cam;
  fd.mode = render::RenderMode::Emission;
  fd.sampling = sampling;
  fd.max_level = h.finest_level();
  return fd;
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture, "slicer, linear sampling: raw emission of a linear field within "
                              "1e-5 of its analytic integral on every pixel away from the "
                              "domain's x and y faces (bubble, deep, split grids, rgba32f)") {
  std::vector<std::pair<std::string, amr::Hierarchy>> cases;
  cases.emplace_back("bubble", amrvr::gen::make_preset("bubble"));
  cases.emplace_back("deep", amrvr::gen::make_preset("deep"));
  cases.emplace_back("split", test::split_hierarchy());
  for (auto& [name, h] : cases) {
    test::set_linear_xy(h);
    const double margin = std::max(h.cell_size(0)[0], h.cell_size(0)[1]);
    const auto tree = amrvr::spatial::KdTree::build(h, h.finest_level());
    // 0: whole grid images; 9: every image split into pieces (of 5 own cells between overlaps).
    for (const std::uint32_t max_dim : {0U, 9U}) {
      if (max_dim != 0 && name == "bubble") continue; // thousands of pieces; split tests the rest
      avk::SliceRenderer gpu(ctx(), h,
                             {.target = avk::TargetFormat::Rgba32f, .max_image_dim = max_dim});
      for (const auto& view : test::continuity_views(h)) {
        CAPTURE(name);
        CAPTURE(view.name);
        CAPTURE(max_dim);
        const auto rf =
            render::resolve(emission_frame(h, view.camera, render::Sampling::Linear), h);
        avk::SliceRenderStats st;
        const auto img = gpu.render(tree, rf, &st);
        if (max_dim != 0) CHECK(st.pieces_drawn > st.patches_drawn);
        const test::EmissionCheck e =
            test::check_linear_emission(h, view.camera, img, margin, 1e-5);
        std::printf("slicer linear, raw emission of 1 + x/2 + y/4, %s, %s, %s: %d pixels, max "
                    "rel error %.2e\n",
                    name.c_str(), view.name.c_str(), max_dim == 0 ? "whole images" : "split images",
                    e.checked, e.max_rel);
        CHECK(e.checked > 300);
        CHECK(e.over == 0);
      }
    }
  }
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: linear frames upload ghost layers and say how much, "
                              "nearest frames upload none and match the CPU slice integration") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  test::set_linear_xy(h);
  const auto tree = amrvr::spatial::KdTree::build(h, h.finest_level());
  const auto cam = test::continuity_views(h)[1].camera;
  avk::SliceRenderer gpu(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
  // Nearest first, then linear, then nearest again: the residency is remade each time.
  for (const auto sampling :
       {render::Sampling::Nearest, render::Sampling::Linear, render::Sampling::Nearest}) {
    CAPTURE(std::string(render::to_string(sampling)));
    const auto rf = render::resolve(emission_frame(h, cam, sampling), h);
    avk::SliceRenderStats st;
    const auto img = gpu.render(tree, rf, &st);
    const auto cpu = render::render_cpu(
                         h, tree, rf, {.threads = 2, .integration = render::CpuIntegration::Slice})
                         .image;
    double peak = 0.0, diff = 0.0;
    for (std::size_t i = 0; i < img.rgba.size(); ++i) {
      peak = std::max(peak, std::abs(cpu.rgba[i]));
      diff = std::max(diff, std::abs(img.rgba[i] - cpu.rgba[i]));
    }
    CHECK(peak > 1.0);
    CHECK(diff <= 1e-5 * peak);
    if (sampling == render::Sampling::Nearest) {
      CHECK(st.bytes_ghost == 0);
    } else {
      // Every grid of this hierarchy is drawn: its layer is (n+2)³ - n³ texels of 4 bytes.
      std::uint64_t want = 0;
      for (const auto& lev : h.levels)
        for (const auto& g : lev.grids)
          want += 4U * static_cast<std::uint64_t>(amr::ghosted_box(g.box).num_cells() -
                                                  g.box.num_cells());
      CHECK(st.bytes_ghost == want);
      CHECK(st.bytes_ghost < st.bytes_resident);
    }
  }
}

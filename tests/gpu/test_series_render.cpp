// A time series drawn by one renderer (issue 18): SliceRenderer::set_hierarchy keeps the resident
// grids of a step whose structure is unchanged and uploads again only those whose values
// changed, giving the same image as a fresh renderer; `amrvr render --step/--time/--steps` end
// to end (frame files, progress lines, what the animation reused); `cluster --local --step`.
#include "gpu_fixture.hpp"

#include "amr/memory_source.hpp"
#include "gen/presets.hpp"
#include "io/image.hpp"
#include "io/plotfile.hpp"
#include "render/frame.hpp"
#include "spatial/kd_tree.hpp"
#include "support/image_compare.hpp"
#include "support/temp_dir.hpp"
#include "vk/slice_renderer.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <memory>
#include <string>

using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;
namespace render = amrvr::render;
namespace amr = amrvr::amr;

namespace series_render_test {

// preset:small at `time`, with grid `changed` (if any) of level 2 scaled by 1.5.
amr::Hierarchy small_step(double time, int changed = -1) {
  amr::Hierarchy h = amrvr::gen::make_preset("small");
  h.time = time;
  auto data = dynamic_cast<const amr::MemorySource&>(*h.source()).data();
  if (changed >= 0)
    for (double& v : data.at(2).at(static_cast<std::size_t>(changed)).at(0))
      v *= 1.5;
  h.set_source(std::make_shared<amr::MemorySource>(std::move(data)));
  return h;
}

bool same_image(const render::Image& a, const render::Image& b) {
  return a.width == b.width && a.height == b.height && a.rgba == b.rgba;
}

int run_series_cli(const std::string& args, std::string* out) {
  return amrvr::test::run_command(
      "AMRVR_VALIDATION=1 " + std::string(AMRVR_BINARY) + " " + args + " 2>&1", out);
}

} // namespace series_render_test

using series_render_test::run_series_cli;
using series_render_test::same_image;
using series_render_test::small_step;

TEST_CASE_FIXTURE(
    GpuFixture, "gpu: a series step with the same structure uploads only the grids that changed") {
  const amr::Hierarchy h0 = small_step(0.0);
  const amr::Hierarchy h1 = small_step(1.0, 0);
  const amr::Hierarchy other = amrvr::gen::make_preset("small", 2);
  REQUIRE(amr::same_structure(h0, h1));
  REQUIRE_FALSE(amr::same_structure(h0, other));
  render::FrameDescription fd;
  fd.width = 48;
  fd.height = 40;
  fd.mode = render::RenderMode::Emission; // every grid is drawn, none skipped by a TF
  const auto rf = render::resolve(fd, h0);
  const auto tree = amrvr::spatial::KdTree::build(h0, rf.max_level);

  avk::SliceRenderer r(ctx(), h0, {.target = avk::TargetFormat::Rgba32f});
  avk::SliceRenderStats st;
  (void)r.render(tree, rf, &st);
  const std::uint64_t n = st.grids_uploaded;
  CHECK(n == static_cast<std::uint64_t>(h0.num_grids()));
  CHECK(st.grids_unchanged == 0);

  CHECK(r.set_hierarchy(h1));
  const render::Image img1 = r.render(tree, rf, &st);
  CHECK(st.grids_changed == 1);
  CHECK(st.grids_unchanged == n - 1);
  CHECK(st.grids_uploaded == n + 1);
  avk::SliceRenderer fresh(ctx(), h1, {.target = avk::TargetFormat::Rgba32f});
  CHECK(same_image(img1, fresh.render(tree, rf)));

  // The same step again: nothing changed, nothing uploaded.
  CHECK(r.set_hierarchy(h1));
  (void)r.render(tree, rf, &st);
  CHECK(st.grids_changed == 1);
  CHECK(st.grids_unchanged == 2 * (n - 1) + 1);
  CHECK(st.grids_uploaded == n + 1);

  // Another structure: the residency starts over, with the new structure's tree.
  CHECK_FALSE(r.set_hierarchy(other));
  const auto rf2 = render::resolve(fd, other);
  const auto tree2 = amrvr::spatial::KdTree::build(other, rf2.max_level);
  const render::Image img2 = r.render(tree2, rf2, &st);
  CHECK(st.grids_uploaded == static_cast<std::uint64_t>(other.num_grids()));
  CHECK(st.grids_unchanged == 0);
  avk::SliceRenderer fresh2(ctx(), other, {.target = avk::TargetFormat::Rgba32f});
  CHECK(same_image(img2, fresh2.render(tree2, rf2)));
}

TEST_CASE("amrvr render --steps: one frame per step, reusing the device, tree and grids") {
  amrvr::test::TempDir d("series-render");
  // Steps 0 and 1 share their structure (step 1 changes one grid), step 2 is another structure.
  amrvr::io::write_plotfile(small_step(0.0), d / "s" / "plt0");
  amrvr::io::write_plotfile(small_step(0.5, 1), d / "s" / "plt1");
  amr::Hierarchy third = amrvr::gen::make_preset("small", 2);
  third.time = 1.0;
  amrvr::io::write_plotfile(third, d / "s" / "plt2");
  const std::string s = (d / "s").string();
  std::string out;
  REQUIRE_MESSAGE(run_series_cli("render " + s +
                                     " --steps 0..2 --size 32x24 --mode emission --out " +
                                     (d / "f_%03d.png").string(),
                                 &out) == 0,
                  out);
  for (const char* f : {"f_000.png", "f_001.png", "f_002.png"})
    CHECK(std::filesystem::exists(d / f));
  CHECK_FALSE(std::filesystem::exists(d / "f_003.png"));
  CHECK(out.find("frame 1/3: step 0, time 0 -> ") != std::string::npos);
  CHECK(out.find("frame 2/3: step 1, time 0.5 -> " + (d / "f_001.png").string() +
                 " (structure kept, kd-tree reused)") != std::string::npos);
  CHECK(out.find("frame 3/3: step 2, time 1 -> " + (d / "f_002.png").string() +
                 " (structure changed, kd-tree built)") != std::string::npos);
  const auto g0 = amrvr::gen::make_preset("small").num_grids();
  const auto g2 = third.num_grids();
  CHECK(out.find("structure kept on 1 step changes; 2 kd-trees built; grids uploaded " +
                 std::to_string(g0 + 1 + g2) +
                 " (1 of them changed since the last step), kept "
                 "unchanged " +
                 std::to_string(g0 - 1)) != std::string::npos);
  CHECK(out.find("validation") == std::string::npos);

  // --step and --time pick the same frame as the animation drew; a stride skips steps.
  REQUIRE(run_series_cli("render " + s + " --time 0.6 --size 32x24 --mode emission --raw " +
                             (d / "t.npy").string(),
                         &out) == 0);
  REQUIRE(run_series_cli("render " + s + " --steps 1..2:2 --size 32x24 --mode emission --raw " +
                             (d / "a_%d.npy").string(),
                         &out) == 0);
  CHECK(out.find("1 frames") != std::string::npos);
  CHECK(amrvr::test::file_bytes(d / "t.npy") == amrvr::test::file_bytes(d / "a_0.npy"));
  REQUIRE(run_series_cli("render " + s + " --step 1 --size 32x24 --mode emission --raw " +
                             (d / "u.npy").string(),
                         &out) == 0);
  CHECK(amrvr::test::file_bytes(d / "u.npy") == amrvr::test::file_bytes(d / "t.npy"));

  // Errors: a step out of range, a pattern without a frame number, both --step and --time.
  CHECK(run_series_cli("render " + s + " --step 3 --out " + (d / "x.png").string(), &out) == 1);
  CHECK(out.find("expected a step of " + s + " (0..2, 3 steps), got 3") != std::string::npos);
  CHECK(run_series_cli("render " + s + " --steps 0..1 --out " + (d / "x.png").string(), &out) == 1);
  CHECK(out.find("expected a file name with one frame number conversion") != std::string::npos);
  CHECK(run_series_cli("render " + s + " --step 1 --time 0 --out " + (d / "x.png").string(),
                       &out) == 1);
  CHECK(out.find("--step and --time both pick a step") != std::string::npos);
}

// The cluster (WORK's scene names the step and each node opens it): the same image as
// `render --step 1` within 2/255 (float16 partial images, as test_remote_e2e.cpp), and not step
// 0's.
TEST_CASE("cluster series: `cluster --local 2 --step 1` draws step 1, as `render --step 1` does") {
  amrvr::test::TempDir d("cluster-series");
  // Two steps that differ visibly: preset:small with seeds 1 and 2, at times 0 and 1.
  for (int i = 0; i < 2; ++i) {
    amrvr::amr::Hierarchy h = amrvr::gen::make_preset("small", static_cast<std::uint64_t>(i + 1));
    h.time = i;
    amrvr::io::write_plotfile(h, d / "s" / ("plt" + std::to_string(i)));
  }
  const std::string bin = std::string("LP_NUM_THREADS=1 ") + AMRVR_BINARY;
  const std::string frame = " --size 48x40 --tf viridis --tf-range 1,3.5 --quiet --out ";
  std::string out;
  REQUIRE_MESSAGE(amrvr::test::run_command(bin + " render " + (d / "s").string() + " --step 1" +
                                               frame + (d / "single.png").string() + " 2>&1",
                                           &out) == 0,
                  out);
  REQUIRE_MESSAGE(amrvr::test::run_command(bin + " render " + (d / "s").string() + " --step 0" +
                                               frame + (d / "step0.png").string() + " 2>&1",
                                           &out) == 0,
                  out);
  REQUIRE_MESSAGE(amrvr::test::run_command(bin + " cluster --local 2 " + (d / "s").string() +
                                               " --step 1" + frame + (d / "cluster.png").string() +
                                               " 2>&1",
                                           &out) == 0,
                  out);
  const auto single = amrvr::io::read_png(d / "single.png");
  const auto step0 = amrvr::io::read_png(d / "step0.png");
  const auto clustered = amrvr::io::read_png(d / "cluster.png");
  // float16 partial images on the cluster side: within 2/255 (as test_remote_e2e.cpp).
  CHECK(amrvr::test::max_channel_diff(clustered.rgba, single.rgba) <= 2);
  CHECK(amrvr::test::max_channel_diff(step0.rgba, single.rgba) > 20);
}

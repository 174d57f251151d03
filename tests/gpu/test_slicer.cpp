// The Vulkan slice renderer against the CPU renderer's Slice integration (same sample points,
// same segments), and the coverage debug mode proving exact shared edges: every (pixel, plane)
// sample is drawn by exactly one patch.
#include "gpu_fixture.hpp"

#include "amr/memory_source.hpp"
#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/image.hpp"
#include "render/cpu_renderer.hpp"
#include "render/ray_walker.hpp"
#include "spatial/kd_tree.hpp"
#include "support/temp_dir.hpp"
#include "vk/slice_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;
namespace render = amrvr::render;

namespace {

struct Diff {
  double max_abs = 0.0;
  double rmse = 0.0;
};

Diff compare(const render::Image& a, const render::Image& b) {
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  Diff d;
  double sum = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    const double e = std::abs(a.rgba[i] - b.rgba[i]);
    d.max_abs = std::max(d.max_abs, e);
    sum += e * e;
  }
  d.rmse = std::sqrt(sum / static_cast<double>(a.rgba.size()));
  return d;
}

// `remedy` off: the target exactly as asked; on: the default renderer (rgba16f frames predicted
// to stagnate go to rgba32f).
Diff gpu_vs_cpu(avk::Context& ctx, const amrvr::amr::Hierarchy& h, render::FrameDescription fd,
                avk::TargetFormat target, bool remedy = false) {
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx, h, {.target = target, .float16_remedy = remedy});
  const render::Image g = gpu.render(tree, rf);
  const auto cpu = render::render_cpu(h, tree, rf.desc,
                                      {.threads = 2, .integration = render::CpuIntegration::Slice});
  double peak = 0.0;
  for (const double v : cpu.image.rgba)
    peak = std::max(peak, v);
  CHECK(peak > 0.05); // the view shows something
  const Diff d = compare(g, cpu.image);
  std::printf("slicer %s %s %s vs CPU slice: max abs %.3g, rmse %.3g (peak %.3g)\n",
              render::to_string(rf.desc.mode), render::to_string(rf.desc.sampling),
              avk::to_string(target), d.max_abs, d.rmse, peak);
  return d;
}

render::FrameDescription small_frame(int w, int h) {
  render::FrameDescription fd;
  fd.width = w;
  fd.height = h;
  return fd;
}

// One level, domain 12 x 10 x 8 cells; either one grid or split into uneven grids.
amrvr::amr::Hierarchy block(bool split) {
  amrvr::amr::Hierarchy h;
  h.name = split ? "split block" : "one block";
  h.fields = {"density"};
  h.prob_lo = {0, 0, 0};
  h.prob_hi = {1.2, 1.0, 0.8};
  amrvr::amr::Level level;
  level.domain = amrvr::amr::Box{{0, 0, 0}, {11, 9, 7}};
  if (!split) {
    level.grids.push_back({level.domain, {}});
  } else {
    const int xs[] = {0, 3, 8, 12}, ys[] = {0, 5, 10}, zs[] = {0, 2, 7, 8};
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 3; ++i)
          level.grids.push_back({amrvr::amr::Box{{xs[i], ys[j], zs[k]},
                                                 {xs[i + 1] - 1, ys[j + 1] - 1, zs[k + 1] - 1}},
                                 {}});
  }
  h.levels.push_back(level);
  amrvr::amr::fill_from_function(h, [](int, const amrvr::amr::Vec3d&) { return 1.0; });
  return h;
}

// `whole_patches`: the kd-tree keeps one patch per grid (no cost-balancing halving).
render::Image coverage(avk::Context& ctx, const amrvr::amr::Hierarchy& h,
                       const render::FrameDescription& fd, bool whole_patches = false) {
  const auto rf = render::resolve(fd, h);
  amrvr::spatial::KdTreeOptions topt;
  if (whole_patches) topt.max_patch_cost_fraction = 0.0;
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level, topt);
  if (whole_patches) REQUIRE(tree.patches().size() == h.levels[0].grids.size());
  avk::SliceRenderer gpu(ctx, h, {.target = avk::TargetFormat::Rgba32f, .coverage = true});
  return gpu.render(tree, rf);
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture,
                  "slicer: small dvr nearest matches CPU slice (rgba32f 1e-4, rgba16f 5e-3)") {
  const auto h = amrvr::gen::make_preset("small");
  const auto fd = small_frame(96, 80);
  CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba32f).max_abs < 1e-4);
  CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba16f).max_abs < 5e-3);
  // 8-bit blending rounds every slice: measurably worse (the paper's Figure 9), yet the same image.
  const Diff d8 = gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba8);
  CHECK(d8.max_abs > 5e-3);
  CHECK(d8.max_abs < 0.1);
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: bubble (max level 1) dvr nearest matches CPU slice (rgba32f "
                              "1e-4, default rgba16f 5e-3, raw rgba16f bounded 2e-2)") {
  const auto h = amrvr::gen::make_preset("bubble");
  auto fd = small_frame(96, 96);
  fd.max_level = 1;
  CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba32f).max_abs < 1e-4);
  // Measured on lavapipe: max abs 1.1e-2, RMSE 1.4e-3 — hundreds of fp16 blends of a nearly
  // opaque bubble round away more than issue 4's 5e-3 (which `small` meets); bounded here so a
  // regression shows, the gap is reported.
  CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba16f).max_abs < 2e-2);
  // The default renderer predicts that and draws the frame into rgba32f: issue 4's 5e-3 holds.
  CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba16f, true).max_abs < 5e-3);
}

TEST_CASE_FIXTURE(GpuFixture,
                  "slicer: small in every mode and sampling matches CPU slice in rgba32f") {
  const auto h = amrvr::gen::make_preset("small");
  const amrvr::amr::Vec3d c{(h.prob_lo[0] + h.prob_hi[0]) / 2, (h.prob_lo[1] + h.prob_hi[1]) / 2,
                            (h.prob_lo[2] + h.prob_hi[2]) / 2};
  const double ext = h.prob_hi[0] - h.prob_lo[0];
  SUBCASE("default view") {
    for (const auto mode :
         {render::RenderMode::Dvr, render::RenderMode::Emission, render::RenderMode::Mip}) {
      for (const auto sampling : {render::Sampling::Nearest, render::Sampling::Linear}) {
        auto fd = small_frame(64, 48);
        fd.mode = mode;
        fd.sampling = sampling;
        if (mode != render::RenderMode::Dvr) {
          const auto range = render::field_range(h, 0);
          fd.tf = render::TransferFunction::preset("viridis", range.min, range.max);
        }
        CAPTURE(render::to_string(mode));
        CAPTURE(render::to_string(sampling));
        CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba32f).max_abs < 1e-4);
      }
    }
  }
  SUBCASE("orthographic, along the main diagonal") {
    auto fd = small_frame(64, 64);
    fd.camera = render::Camera::orthographic(c, {-1, -1, -1}, {0, 0, 1}, 1.8 * ext);
    CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba32f).max_abs < 1e-4);
  }
  SUBCASE("perspective with the eye inside the domain") {
    auto fd = small_frame(64, 64);
    fd.camera = render::Camera::perspective(
        {c[0] + 0.13 * ext, c[1] - 0.07 * ext, c[2] + 0.05 * ext},
        {c[0] - ext, c[1] + 0.3 * ext, c[2] - 0.2 * ext}, {0, 0, 1}, 70.0);
    CHECK(gpu_vs_cpu(ctx(), h, fd, avk::TargetFormat::Rgba32f).max_abs < 1e-4);
  }
}

TEST_CASE_FIXTURE(GpuFixture, "slicer: raw-field emission matches CPU slice") {
  const auto h = amrvr::gen::make_preset("small");
  auto fd = small_frame(64, 48);
  fd.mode = render::RenderMode::Emission;
  const auto rf = render::resolve(fd, h);
  REQUIRE_FALSE(rf.desc.tf.has_value());
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
  const render::Image g = gpu.render(tree, rf);
  const auto cpu = render::render_cpu(h, tree, rf.desc,
                                      {.threads = 2, .integration = render::CpuIntegration::Slice});
  double peak = 0.0;
  for (const double v : cpu.image.rgba)
    peak = std::max(peak, std::abs(v));
  REQUIRE(peak > 0.0);
  const Diff d = compare(g, cpu.image);
  std::printf("slicer raw emission rgba32f vs CPU slice: max abs %.3g (relative %.3g)\n", d.max_abs,
              d.max_abs / peak);
  CHECK(d.max_abs / peak < 1e-5);
}

namespace {

// Samples of each patch crossing on the ray, counted in double like the CPU slice integration:
// its planes, or one midpoint sample for a crossing with no plane in it.
std::int64_t expected_samples(const render::RayWalker& walker, const render::SlicePlanes& planes,
                              const render::Ray& ray) {
  std::vector<render::PatchSegment> segs;
  walker.patches_along(ray, segs);
  const double d0 = glm::dot(ray.origin - planes.reference_point, planes.normal);
  const double g = glm::dot(ray.dir, planes.normal);
  std::int64_t n = 0;
  for (const auto& seg : segs) {
    const int level = walker.tree().patches()[static_cast<std::size_t>(seg.patch)].grid.level;
    const double delta = planes.spacing[static_cast<std::size_t>(level)];
    auto t_of = [&](double k) { return (k * delta - d0) / g; };
    double k = std::ceil((d0 + seg.t0 * g) / delta);
    while (t_of(k) < seg.t0)
      k += 1.0;
    while (t_of(k - 1.0) >= seg.t0)
      k -= 1.0;
    if (!(t_of(k) < seg.t1)) {
      if (seg.t1 > seg.t0) ++n;
      continue;
    }
    for (; t_of(k) < seg.t1; k += 1.0)
      ++n;
  }
  return n;
}

// Coverage images of one hierarchy and of the same domain as one patch: R counts the samples
// drawn, and must equal the CPU slice rule's count for each tree (planes per crossing, or one
// midpoint sample for a plane-less crossing). G sums their segment lengths: the chord of the ray
// in the domain for both, since every crossing is covered exactly once.
// `planes_on_faces` (axis views): which patch owns a plane lying exactly on a face is decided by
// rounding, differently in float and double (docs/numerics.md case 3), so there the counts are
// not compared with the CPU's; the sums of s still must tile each ray.
void check_same_coverage(avk::Context& ctx, const render::FrameDescription& fd,
                         bool planes_on_faces = false) {
  const auto h_one = block(false);
  const auto one = coverage(ctx, h_one, fd, true);
  const auto h_many = block(true);
  const auto many = coverage(ctx, h_many, fd);
  const auto many_tree = amrvr::spatial::KdTree::build(h_many, 0);
  CHECK(many_tree.patches().size() >= 18);
  REQUIRE(many.rgba.size() == one.rgba.size());
  const auto rf = render::resolve(fd, h_one);
  const auto tree =
      amrvr::spatial::KdTree::build(h_one, rf.max_level, {.max_patch_cost_fraction = 0.0});
  const render::CameraFrame cam(*rf.desc.camera, fd.width, fd.height);
  const render::RayWalker walker(h_one, tree);
  const render::RayWalker many_walker(h_many, many_tree);
  const auto planes = render::slice_planes(h_one, cam, rf.desc.samples_per_cell);
  std::int64_t samples = 0, differing = 0;
  double max_chord_err = 0.0, max_many_err = 0.0;
  for (int j = 0; j < fd.height; ++j)
    for (int i = 0; i < fd.width; ++i) {
      const double* a = one.pixel(i, j);
      const double* b = many.pixel(i, j);
      samples += static_cast<std::int64_t>(a[0]);
      double t0 = 0, t1 = 0;
      const auto ray = cam.ray(i + 0.5, j + 0.5);
      if (static_cast<double>(expected_samples(walker, planes, ray)) != a[0]) ++differing;
      if (static_cast<double>(expected_samples(many_walker, planes, ray)) != b[0]) ++differing;
      const double chord = walker.clip_to_domain(ray, t0, t1) ? t1 - t0 : 0.0;
      max_chord_err = std::max(max_chord_err, std::abs(a[1] - chord));
      max_many_err = std::max(max_many_err, std::abs(b[1] - chord));
    }
  std::printf("coverage: %lld samples in one patch, %lld pixel counts differ from the CPU's, |sum "
              "s - chord| "
              "%.3g one patch, %.3g many\n",
              static_cast<long long>(samples), static_cast<long long>(differing), max_chord_err,
              max_many_err);
  CHECK(samples > 1000);
  if (!planes_on_faces) CHECK(differing == 0);
  CHECK(max_chord_err < 1e-5);
  CHECK(max_many_err < 1e-5);
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture,
                  "slicer coverage: 18 patches draw every pixel-plane sample exactly once") {
  auto fd = small_frame(80, 64);
  SUBCASE("oblique perspective (default view)") {
    check_same_coverage(ctx(), fd);
  }
  SUBCASE("orthographic exactly along z: planes on cell and patch faces") {
    fd.camera = render::Camera::orthographic({0.6, 0.5, 0.4}, {0, 0, -1}, {0, 1, 0}, 1.5);
    check_same_coverage(ctx(), fd, true);
  }
  SUBCASE("perspective exactly along x") {
    fd.camera = render::Camera::perspective({3.0, 0.5, 0.4}, {0.6, 0.5, 0.4}, {0, 0, 1}, 30.0);
    check_same_coverage(ctx(), fd, true);
  }
  SUBCASE("eye inside a patch") {
    fd.camera = render::Camera::perspective({0.45, 0.52, 0.33}, {1.2, 0.9, 0.1}, {0, 0, 1}, 80.0);
    check_same_coverage(ctx(), fd);
  }
}

namespace {

// Per-pixel sample counts of the coverage mode equal the CPU slice integration's.
void check_counts_vs_cpu(avk::Context& ctx, const amrvr::amr::Hierarchy& h,
                         const render::FrameDescription& fd) {
  const auto rf = render::resolve(fd, h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  const auto img = coverage(ctx, h, fd);
  const render::CameraFrame cam(*rf.desc.camera, fd.width, fd.height);
  const render::RayWalker walker(h, tree);
  const auto planes = render::slice_planes(h, cam, rf.desc.samples_per_cell);
  std::int64_t total = 0, differing = 0;
  for (int j = 0; j < fd.height; ++j)
    for (int i = 0; i < fd.width; ++i) {
      const auto expected = expected_samples(walker, planes, cam.ray(i + 0.5, j + 0.5));
      total += expected;
      if (static_cast<double>(expected) != img.pixel(i, j)[0]) ++differing;
    }
  std::printf("%s coverage: %d patches, %lld samples, %lld pixels differ from the CPU count\n",
              h.name.c_str(), static_cast<int>(tree.patches().size()),
              static_cast<long long>(total), static_cast<long long>(differing));
  CHECK(tree.patches().size() > 20);
  CHECK(total > 10000);
  CHECK(differing == 0);
}

} // namespace

TEST_CASE_FIXTURE(
    GpuFixture,
    "slicer coverage: constant preset, 4 levels, per-pixel sample counts equal the CPU's") {
  check_counts_vs_cpu(ctx(), amrvr::gen::make_preset("constant"), small_frame(64, 64));
}

TEST_CASE_FIXTURE(
    GpuFixture, "slicer coverage: eye inside the small preset, per-pixel counts equal the CPU's") {
  // Regression: with a near plane at 1e-6 of the far distance, distant slices were lost to depth
  // clipping by rounding (NDC depth 1 - near/w); the slicer now draws at constant depth and
  // clips polygons to the frustum itself.
  const auto h = amrvr::gen::make_preset("small");
  const amrvr::amr::Vec3d c{(h.prob_lo[0] + h.prob_hi[0]) / 2, (h.prob_lo[1] + h.prob_hi[1]) / 2,
                            (h.prob_lo[2] + h.prob_hi[2]) / 2};
  const double ext = h.prob_hi[0] - h.prob_lo[0];
  auto fd = small_frame(64, 64);
  fd.camera = render::Camera::perspective({c[0] + 0.13 * ext, c[1] - 0.07 * ext, c[2] + 0.05 * ext},
                                          {c[0] - ext, c[1] + 0.3 * ext, c[2] - 0.2 * ext},
                                          {0, 0, 1}, 70.0);
  check_counts_vs_cpu(ctx(), h, fd);
}

TEST_CASE(
    "amrvr render --renderer vulkan: same raw image as --renderer cpu --cpu-integration slice") {
  const amrvr::test::TempDir dir("slicer_cli");
  const std::string gpu = (dir / "gpu.npy").string(), cpu = (dir / "cpu.npy").string();
  const std::string png = (dir / "gpu.png").string();
  const std::string common =
      std::string(AMRVR_BINARY) + " render preset:small --size 40x32 --mode emission --tf viridis ";
  std::string out;
  REQUIRE(amrvr::test::run_command(common + "--renderer vulkan --target rgba32f --raw " + gpu +
                                       " --out " + png + " 2>&1",
                                   &out) == 0);
  INFO(out);
  CHECK(out.find("vulkan") != std::string::npos);
  REQUIRE(amrvr::test::run_command(
              common + "--renderer cpu --cpu-integration slice --raw " + cpu + " 2>&1", &out) == 0);
  const auto a = amrvr::io::read_npy(gpu);
  const auto b = amrvr::io::read_npy(cpu);
  REQUIRE(a.shape == std::vector<std::size_t>{32, 40, 4});
  REQUIRE(a.shape == b.shape);
  double max_abs = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    max_abs = std::max(max_abs, static_cast<double>(std::abs(a.data[i] - b.data[i])));
    peak = std::max(peak, static_cast<double>(b.data[i]));
  }
  CHECK(peak > 0.05);
  CHECK(max_abs < 1e-4);
  CHECK(amrvr::test::run_command(
            common + "--renderer vulkan --target rgba12 --raw " + gpu + " 2>&1", &out) != 0);
  CHECK(out.find("rgba12") != std::string::npos);
}

TEST_CASE_FIXTURE(
    GpuFixture, "gpu: a frame past the GPU timeout ends with GpuTimeout after the device is idle") {
  // Issue 15: a wait that gave up used to throw at once, and unwinding destroyed the fence and
  // command buffer lavapipe was still executing (a crash). Now the error comes only after the
  // device is idle; the fixture fails on any validation message, and the renderer draws on.
  const auto h = amrvr::gen::make_preset("small");
  const auto rf = render::resolve(small_frame(384, 384), h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer gpu(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
  const render::Image before = gpu.render(tree, rf); // grids resident: only the frame can time out
  const double kept = ctx().gpu_timeout();
  ctx().set_gpu_timeout(1e-9);
  std::string message;
  try {
    (void)gpu.render(tree, rf);
  } catch (const avk::GpuTimeout& e) {
    message = e.what();
  }
  ctx().set_gpu_timeout(kept);
  CAPTURE(message);
  CHECK(message.find("slice render: the GPU did not finish within the GPU timeout of 1e-09 s") ==
        0);
  CHECK(message.find("--gpu-timeout") != std::string::npos);
  CHECK(message.find("the device is idle again") != std::string::npos);
  const render::Image after = gpu.render(tree, rf);
  CHECK(after.rgba == before.rgba);
  CHECK_THROWS_AS(ctx().set_gpu_timeout(-1.0), amrvr::DataError);
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "gpu: patches on no pixel centre are culled and the image stays bit for bit the same") {
  // A deep hierarchy of many small grids at a small image: most fine patches are sub-pixel.
  const auto h = amrvr::gen::make_cluster(3, 6, 16);
  for (const bool ortho : {false, true}) {
    CAPTURE(ortho);
    render::FrameDescription fd = small_frame(61, 47);
    if (ortho)
      fd.camera = render::Camera::orthographic({0.5, 0.5, 0.5}, {-0.3, -0.5, -0.8}, {0, 0, 1}, 1.2);
    const auto rf = render::resolve(fd, h);
    const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
    avk::SliceRenderer culled(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
    avk::SliceRenderer all(ctx(), h,
                           {.target = avk::TargetFormat::Rgba32f, .cull_subpixel_patches = false});
    avk::SliceRenderStats sc, sa;
    const render::Image a = culled.render(tree, rf, &sc);
    const render::Image b = all.render(tree, rf, &sa);
    CHECK(sc.patches_culled > sa.patches_drawn / 20);
    CHECK(sa.patches_culled == 0);
    CHECK(sc.patches_drawn + sc.patches_culled == sa.patches_drawn);
    CHECK(a.rgba == b.rgba);
  }
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "gpu: a frame whose grids exceed the GPU memory budget is drawn in passes, same image") {
  // Issue 15: eviction in draw order within a frame. Each pass blends onto the last in the same
  // order, so the image is bit for bit the one drawn with everything resident.
  const auto h = amrvr::gen::make_preset("small");
  const auto rf = render::resolve(small_frame(96, 80), h);
  const auto tree = amrvr::spatial::KdTree::build(h, rf.max_level);
  avk::SliceRenderer roomy(ctx(), h, {.target = avk::TargetFormat::Rgba32f});
  avk::SliceRenderStats sr;
  const render::Image a = roomy.render(tree, rf, &sr);
  CHECK(sr.passes == 1);
  // A quarter of what the frame holds resident.
  const std::uint64_t budget = sr.bytes_resident / 4;
  avk::SliceRenderer tight(ctx(), h,
                           {.target = avk::TargetFormat::Rgba32f, .gpu_memory_budget = budget});
  avk::SliceRenderStats st;
  const render::Image b = tight.render(tree, rf, &st);
  CAPTURE(st.passes);
  CHECK(st.passes >= 4);
  CHECK(st.bytes_resident <= budget + sr.bytes_resident / 8); // at most one grid over
  CHECK(b.rgba == a.rgba);
  // The next frame works from what the last pass left resident.
  const render::Image c = tight.render(tree, rf, &st);
  CHECK(c.rgba == a.rgba);
}

// amrvr render [DATASET] --out IMG.png [--raw IMG.npy] [--scene FILE.json]: one frame, with the
// Vulkan slicer by default (where amrvr is built with Vulkan and a device exists), or the exact
// CPU renderer (`--renderer cpu`). Options → scene (frame_options.cpp) → frame (scene.cpp); all
// meaning lives in engine/render, this file only picks the renderer and prints.
#include "commands.hpp"
#include "frame_options.hpp"
#include "render_device.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "render/budget.hpp"
#include "render/cpu_renderer.hpp"
#include "render/frame.hpp"
#include "render/grid_overlay.hpp"
#include "render/level_of_detail.hpp"
#include "render/scene.hpp"
#include "spatial/kd_tree.hpp"
#ifdef AMRVR_WITH_VULKAN
#include "vk/renderer_settings.hpp"
#include "vk/slice_renderer.hpp"
#endif

#include <sys/resource.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

namespace amrvr::app {

namespace {

using Clock = std::chrono::steady_clock;

double secs(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The process's peak resident set (getrusage: Linux reports ru_maxrss in KiB).
std::uint64_t peak_rss_bytes() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  return static_cast<std::uint64_t>(u.ru_maxrss) * 1024U;
}

std::string mib(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(bytes) / 1048576.0);
  return buf;
}

void write_outputs(const OutputOptions& out, const render::Scene& scene, const amr::Hierarchy& h,
                   const render::ResolvedFrame& rf, render::Image& image) {
  if (scene.grid_overlay) (void)render::draw_grid_overlay(image, h, rf);
  write_image_outputs(out, image, rf.desc.tf.has_value(), rf.desc.background);
}

void run_render(const FrameOptions& fo) {
  const OutputOptions out = output_options(fo);
  require_image_output(out);
  const auto t_start = Clock::now();
  render::Scene scene = scene_from_command_line(fo);
  // A renderer chosen on the command line must be there; a default one falls back to the CPU.
  const bool required = renderer_given(fo) || !scene.renderer.device.empty();

  RenderDevice render_device = open_render_device(scene, required);
#ifdef AMRVR_WITH_VULKAN
  std::unique_ptr<vk::Context>& ctx = render_device.ctx;
#endif

  if (out.budget_ms > 0.0) {
    std::string device = "cpu";
#ifdef AMRVR_WITH_VULKAN
    if (ctx) device = ctx->device().name;
#endif
    const auto choice =
        render::choose_for_budget(render::read_accuracy_front(out.accuracy_front), device,
                                  scene.frame.width, scene.frame.height, out.budget_ms);
    if (!choice)
      throw DataError(out.accuracy_front + ": no measured point for device '" + device +
                      "' (run `amrvr bench accuracy` on it)");
    render::apply(choice->point, scene);
#ifdef AMRVR_WITH_VULKAN
    if (scene.renderer.name == render::RendererKind::Cpu) ctx.reset();
#endif
    if (!out.quiet)
      std::printf("budget %.0f ms: %s, %s, max level %d, %g samples per cell, %s volume; predicted "
                  "%.0f ms, "
                  "RMSE %.2g against the full-hierarchy image%s\n",
                  out.budget_ms, choice->point.renderer.c_str(), choice->point.target.c_str(),
                  choice->point.max_level, choice->point.samples_per_cell,
                  choice->point.volume_precision.c_str(), choice->predicted_ms,
                  choice->point.rmse_vs_full,
                  choice->fits ? "" : " (nothing fits the budget: the fastest measured setting)");
  }

  const auto t0 = Clock::now();
  const amr::Hierarchy h = io::open_dataset(scene.dataset);
  const auto t1 = Clock::now();
  const render::ResolvedFrame rf = render::resolve(render::frame_of(scene, h), h);
  const auto t2 = Clock::now();
  const spatial::KdTree tree = render::frame_tree(h, rf);
  const auto t3 = Clock::now();
  const render::RendererSettings& rs = scene.renderer;

#ifdef AMRVR_WITH_VULKAN
  if (ctx) {
    vk::SliceRendererOptions so = vk::slicer_options(rs);
    so.count_fragments = out.stats;
    vk::SliceRenderer slicer(*ctx, h, so);
    vk::SliceRenderStats st;
    render::Image image = slicer.render(tree, rf, &st);
    if (st.values_clamped > 0)
      std::fprintf(stderr,
                   "warning: --volume-precision %s: %llu of %llu values (%.3g %%) are beyond the "
                   "format's range "
                   "(±%s) and were clamped to it\n",
                   render::to_string(rs.volume_precision),
                   static_cast<unsigned long long>(st.values_clamped),
                   static_cast<unsigned long long>(st.values_uploaded),
                   100.0 * static_cast<double>(st.values_clamped) /
                       static_cast<double>(st.values_uploaded),
                   rs.volume_precision == render::VolumePrecision::Half ? "65504" : "3.4e38");
    write_outputs(out, scene, h, rf, image);
    if (out.quiet) return;
    std::printf(
        "%s: %dx%d %s/%s/vulkan %s on %s, field %s, max level %d, %d patches drawn (%d skipped), "
        "%llu slices\n",
        h.name.c_str(), image.width, image.height, render::to_string(rf.desc.mode),
        render::to_string(rf.desc.sampling), vk::to_string(st.target), ctx->device().name.c_str(),
        rf.desc.field.c_str(), rf.max_level, st.patches_drawn, st.patches_skipped,
        static_cast<unsigned long long>(st.slices));
    if (!out.stats) return;
    if (st.float16_checked)
      std::printf(
          "stats: float16 check: predicted rgba16f opacity deficit %.2e (%s 2e-3)%s, %.3f s\n",
          st.float16_deficit, st.float16_stagnates ? "above" : "within",
          st.float16_stagnates
              ? ": this frame was drawn into rgba32f instead (--float16-remedy off keeps rgba16f)"
              : "",
          st.seconds_float16_check);
    if (st.target_reason == render::TargetReason::EmissionAdditive)
      std::printf("stats: float16: an emission frame's float16 sums lose about half an ulp per "
                  "slice, so it was drawn into rgba32f (--float16-remedy off keeps rgba16f)\n");
    std::printf(
        "stats: patches %d drawn, %d skipped (invisible under the transfer function), %d culled "
        "(on no "
        "pixel centre), %d draws in %d multi-draws, %d pass%s%s\n",
        st.patches_drawn, st.patches_skipped, st.patches_culled, st.pieces_drawn, st.draw_groups,
        st.passes, st.passes == 1 ? "" : "es",
        st.passes > 1
            ? " (the frame's grids exceed --gpu-memory-budget: drawn in order, evicting between)"
            : "");
    // 0: the device has no pipeline-statistics queries.
    std::printf("stats: slices %llu, fragments %s\n", static_cast<unsigned long long>(st.slices),
                st.fragments > 0 ? std::to_string(st.fragments).c_str()
                                 : "not counted by this device");
    std::printf("stats: bytes uploaded %llu (%s), resident %llu (%s)\n",
                static_cast<unsigned long long>(st.bytes_uploaded), mib(st.bytes_uploaded).c_str(),
                static_cast<unsigned long long>(st.bytes_resident), mib(st.bytes_resident).c_str());
    const std::uint64_t gpu_bytes = ctx->memory_stats().bytes_allocated;
    std::printf("stats: memory: GPU resident %s (grid images %s, of which ghost layers %s; budget "
                "%s), host peak RSS %s\n",
                mib(gpu_bytes).c_str(), mib(st.bytes_resident).c_str(), mib(st.bytes_ghost).c_str(),
                mib(so.gpu_memory_budget).c_str(), mib(peak_rss_bytes()).c_str());
    std::printf(
        "stats: time open %.3f s, frame setup %.3f s, kd-tree %.3f s, upload %.3f s, gpu %.3f s, "
        "frame %.3f s, total %.3f s\n",
        secs(t0, t1), secs(t1, t2), secs(t2, t3), st.seconds_upload, st.seconds_gpu,
        st.seconds_total, secs(t_start, Clock::now()));
    return;
  }
#endif
  render::CpuRenderResult r = render::render_cpu(h, tree, rf, render::cpu_options(rs));
  write_outputs(out, scene, h, rf, r.image);
  if (out.quiet) return;
  std::printf("%s: %dx%d %s/%s/cpu %s, field %s, max level %d, %d patches (%d skipped), "
              "%lld segments, %lld non-finite\n",
              h.name.c_str(), r.image.width, r.image.height, render::to_string(rf.desc.mode),
              render::to_string(rf.desc.sampling), render::to_string(rs.cpu_integration),
              rf.desc.field.c_str(), rf.max_level, r.stats.patches, r.stats.patches_skipped,
              static_cast<long long>(r.stats.segments),
              static_cast<long long>(r.stats.nonfinite_samples));
  if (out.stats && r.stats.crossing_samples > 0)
    std::printf("stats: slice mode: %lld plane-less patch crossings, one midpoint sample each\n",
                static_cast<long long>(r.stats.crossing_samples));
  if (!out.stats) return;
  std::printf("stats: patches %d drawn, %d skipped (invisible under the transfer function)\n",
              r.stats.patches, r.stats.patches_skipped);
  std::printf("stats: memory: host peak RSS %s\n", mib(peak_rss_bytes()).c_str());
  std::printf(
      "stats: rays %lld, %s %lld, non-finite samples %lld\n", static_cast<long long>(r.stats.rays),
      rs.cpu_integration == render::CpuIntegration::Slice ||
              rf.desc.sampling == render::Sampling::Linear
          ? "samples"
          : "cell segments",
      static_cast<long long>(r.stats.segments), static_cast<long long>(r.stats.nonfinite_samples));
  std::printf(
      "stats: time open %.3f s, frame setup %.3f s, kd-tree %.3f s, data %.3f s, render %.3f s, "
      "total %.3f s\n",
      secs(t0, t1), secs(t1, t2), secs(t2, t3), r.stats.seconds_load, r.stats.seconds_render,
      secs(t_start, Clock::now()));
}

} // namespace

void add_render_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Render one frame to PNG and/or a float32 .npy");
  auto o = add_frame_options(*cmd);
  add_grid_overlay_option(*cmd, *o);
  add_budget_options(*cmd, *o);
  cmd->callback([o] { run_render(*o); });
}

} // namespace amrvr::app

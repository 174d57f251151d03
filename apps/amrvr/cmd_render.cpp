// amrvr render [DATASET] --out IMG.png [--raw IMG.npy] [--scene FILE.json]: one frame, with the
// Vulkan slicer by default (where amrvr is built with Vulkan and a device exists), or the exact
// CPU renderer (`--renderer cpu`); with --steps, an animation of a time series (run_animation).
// Options → scene (frame_options.cpp) → frame (scene.cpp); all meaning lives in engine/render, this
// file only picks the renderer and prints.
#include "commands.hpp"
#include "frame_options.hpp"
#include "render_device.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/series.hpp"
#include "render/budget.hpp"
#include "render/cpu_renderer.hpp"
#include "render/frame.hpp"
#include "render/grid_overlay.hpp"
#include "render/level_of_detail.hpp"
#include "render/scene.hpp"
#include "spatial/kd_tree.hpp"
#include "view/camera_path.hpp"
#ifdef AMRVR_WITH_VULKAN
#include "vk/renderer_settings.hpp"
#include "vk/slice_renderer.hpp"
#endif

#include <sys/resource.h>

#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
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

  [[maybe_unused]] RenderDevice dev = open_render_device(scene, required);
#ifdef AMRVR_WITH_VULKAN
  std::unique_ptr<vk::Context>& ctx = dev.ctx;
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
  const amr::Hierarchy h = io::open_step(scene.dataset, scene.step);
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

// `pattern` with its one printf integer conversion (%d, %4d, %04d) replaced by `frame`.
std::string frame_file(const std::string& pattern, const char* option, int frame) {
  const auto bad = [&] {
    return DataError(std::string(option) + " " + pattern +
                     ": expected a file name with one frame number conversion such as %04d "
                     "(f_%04d.png), got " +
                     (pattern.find('%') == std::string::npos ? "none" : "another use of %"));
  };
  const auto pct = pattern.find('%');
  if (pct == std::string::npos) throw bad();
  auto end = pct + 1;
  while (end < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[end])) != 0)
    ++end;
  if (end >= pattern.size() || pattern[end] != 'd' || end - pct > 4 ||
      pattern.find('%', end) != std::string::npos)
    throw bad();
  const std::string conv = pattern.substr(pct, end + 1 - pct);
  char num[32];
  std::snprintf(num, sizeof num, conv.c_str(), frame);
  return pattern.substr(0, pct) + num + pattern.substr(end + 1);
}

struct AnimationOptions {
  std::string steps;       // A..B[:STRIDE]
  std::string camera_path; // view::CameraPath JSON; frame i of the animation is its frame i
};

// `render --steps`: one frame per step in one process. The device, pipelines, buffers and (while
// the structure is unchanged, amr::same_structure) the kd-tree and the resident grids carry over
// from step to step; a kept grid is uploaded again only where its values changed
// (vk::SliceRenderer::set_hierarchy). Where the scene gives no transfer function range, the first
// step's field range holds for every frame, so a colour means the same value throughout.
void run_animation(const FrameOptions& fo, const AnimationOptions& ao) {
  OutputOptions out = output_options(fo);
  require_image_output(out);
  if (out.budget_ms > 0.0) throw DataError("--budget-ms: for one frame, not with --steps");
  render::Scene scene = scene_from_command_line(fo);
  const bool required = renderer_given(fo) || !scene.renderer.device.empty();
  const io::Series series = io::names_series(scene.dataset)
                                ? io::open_series(scene.dataset)
                                : io::Series{scene.dataset, {{scene.dataset}}, {}};
  const std::vector<int> steps = io::parse_step_range(ao.steps, series.size());
  // Checked before the first frame is drawn: a bad pattern must not cost an animation's time.
  // An animation's frames go to a folder of their own: made here where it does not exist yet.
  for (const auto& [pattern, option] : {std::pair{out.out, "--out"}, std::pair{out.raw, "--raw"}})
    if (!pattern.empty()) {
      const std::filesystem::path dir =
          std::filesystem::path(frame_file(pattern, option, 0)).parent_path();
      if (!dir.empty()) std::filesystem::create_directories(dir);
    }
  const std::optional<view::CameraPath> path =
      ao.camera_path.empty() ? std::nullopt : std::optional(view::CameraPath::read(ao.camera_path));
  [[maybe_unused]] RenderDevice dev = open_render_device(scene, required);
  const render::RendererSettings& rs = scene.renderer;

  std::unique_ptr<amr::Hierarchy> h, previous;
  std::optional<spatial::KdTree> tree;
  int trees_built = 0, structure_kept = 0;
  std::uint64_t grids_uploaded = 0, grids_unchanged = 0, grids_changed = 0;
#ifdef AMRVR_WITH_VULKAN
  std::unique_ptr<vk::SliceRenderer> slicer;
  vk::SliceRendererOptions so = vk::slicer_options(rs);
  std::uint64_t uploaded_before = 0, unchanged_before = 0, changed_before = 0;
#endif
  const auto t_start = Clock::now();
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const int step = steps[i];
    previous = std::move(h); // kept alive until the renderer has let go of it
    h = std::make_unique<amr::Hierarchy>(
        io::names_series(scene.dataset) ? series.open(step) : io::open_dataset(scene.dataset));
    const bool same = previous && amr::same_structure(*previous, *h);
    structure_kept += same ? 1 : 0;
    render::Scene sc = scene;
    if (path) {
      sc.frame.camera = path->at(static_cast<double>(i));
      sc.camera_from_data = {};
    }
    const render::ResolvedFrame rf = render::resolve(render::frame_of(sc, *h), *h);
    if (i == 0 && scene.tf && !scene.tf->preset.empty() && !scene.tf->range && rf.desc.tf)
      scene.tf->range = std::array<double, 2>{rf.desc.tf->vmin(), rf.desc.tf->vmax()};
    // With level of detail the tree depends on the camera too.
    const bool tree_kept =
        same && tree && tree->max_level() == rf.max_level && (rf.desc.lod_pixels <= 0.0 || !path);
    if (!tree_kept) {
      tree.emplace(render::frame_tree(*h, rf));
      ++trees_built;
    }
    render::Image image;
#ifdef AMRVR_WITH_VULKAN
    if (dev.ctx) {
      if (!slicer) {
        slicer = std::make_unique<vk::SliceRenderer>(*dev.ctx, *h, so);
      } else if (!slicer->set_hierarchy(*h)) {
        uploaded_before = unchanged_before = changed_before = 0; // a new residency counts afresh
      }
      vk::SliceRenderStats st;
      image = slicer->render(*tree, rf, &st);
      grids_uploaded += st.grids_uploaded - uploaded_before;
      grids_unchanged += st.grids_unchanged - unchanged_before;
      grids_changed += st.grids_changed - changed_before;
      uploaded_before = st.grids_uploaded;
      unchanged_before = st.grids_unchanged;
      changed_before = st.grids_changed;
    }
#endif
    if (image.width == 0) image = render::render_cpu(*h, *tree, rf, render::cpu_options(rs)).image;
    previous.reset();
    OutputOptions fout = out;
    if (!out.out.empty()) fout.out = frame_file(out.out, "--out", static_cast<int>(i));
    if (!out.raw.empty()) fout.raw = frame_file(out.raw, "--raw", static_cast<int>(i));
    write_outputs(fout, sc, *h, rf, image);
    if (!out.quiet) {
      std::printf("frame %zu/%zu: step %d, time %g -> %s (structure %s, kd-tree %s)\n", i + 1,
                  steps.size(), step, h->time, (fout.out.empty() ? fout.raw : fout.out).c_str(),
                  i == 0 ? "new"
                  : same ? "kept"
                         : "changed",
                  tree_kept ? "reused" : "built");
      std::fflush(stdout);
    }
  }
  if (out.quiet) return;
  std::printf("%zu frames in %.2f s: one device and one set of pipelines; structure kept on %d "
              "step changes; %d kd-trees built",
              steps.size(), secs(t_start, Clock::now()), structure_kept, trees_built);
#ifdef AMRVR_WITH_VULKAN
  if (dev.ctx)
    std::printf("; grids uploaded %llu (%llu of them changed since the last step), kept "
                "unchanged %llu",
                static_cast<unsigned long long>(grids_uploaded),
                static_cast<unsigned long long>(grids_changed),
                static_cast<unsigned long long>(grids_unchanged));
#endif
  std::printf("\n");
}

} // namespace

void add_render_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "render", "Render one frame (or, with --steps, one per step of a time series) to PNG "
                "and/or a float32 .npy");
  auto o = add_frame_options(*cmd);
  add_grid_overlay_option(*cmd, *o);
  add_budget_options(*cmd, *o);
  auto ao = std::make_shared<AnimationOptions>();
  auto* steps = cmd->add_option("--steps", ao->steps,
                                "A..B[:STRIDE]: an animation, one frame per step of the time "
                                "series; --out/--raw then hold a frame number (f_%04d.png)");
  cmd->add_option("--camera-path", ao->camera_path,
                  "with --steps: a camera path JSON (as view's) whose frame i is the camera of "
                  "the animation's frame i")
      ->needs(steps);
  cmd->callback([o, ao] {
    if (ao->steps.empty())
      run_render(*o);
    else
      run_animation(*o, *ao);
  });
}

} // namespace amrvr::app

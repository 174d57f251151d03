// amrvr bench render: the Vulkan slicer's frame times, a Markdown table per preset (issue 4).
//   initial frame    a cold start of one view: open the plotfile (structure), build the kd-tree,
//                    create the renderer, render once (reads every grid it needs from disk and
//                    uploads it); what a user waits for after choosing a data set or a max level.
//   transient frame  the data resident, the camera orbiting 3° about the domain's z axis per
//                    frame (so traversal order and slices change as in interaction); the median
//                    of --repeats frames after one warm-up frame.
// The targets are printed beside the rows they apply to. Speed targets live here, never
// in timed tests.
#include "bench_stats.hpp"
#include "option_parsing.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/dataset.hpp"
#include "io/plotfile.hpp"
#include "render/cpu_renderer.hpp"
#include "render/frame.hpp"
#include "render/level_of_detail.hpp"
#include "spatial/kd_tree.hpp"
#ifdef AMRVR_WITH_VULKAN
#include "vk/renderer_settings.hpp"
#include "vk/slice_renderer.hpp"
#endif

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace amrvr::app {

namespace {

struct BenchRenderOptions {
  std::string presets = "small,bubble,constant";
  std::string sizes = "512,1024";
  std::string data_dir = "build/bench-data";
  std::string device;
  std::string sampling = "nearest"; // render::parse_sampling: linear frames upload ghost layers
  int repeats = 5;
  std::uint32_t draw_group = 0; // SliceRendererOptions::draw_group (0: the default)
  bool cpu = true;              // time the exact CPU renderer beside full-quality rows
};

#ifdef AMRVR_WITH_VULKAN

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ','))
    if (!t.empty()) out.push_back(t);
  return out;
}

using Clock = std::chrono::steady_clock;

double secs(Clock::time_point a) {
  return std::chrono::duration<double>(Clock::now() - a).count();
}

// A plotfile of `preset` under data_dir, generated once: initial frames then read grids from
// disk as they would for real data.
std::filesystem::path plotfile_of(const std::filesystem::path& data_dir,
                                  const std::string& preset) {
  const auto dir = data_dir / preset;
  if (!std::filesystem::exists(dir / "Header")) {
    std::printf("generating %s into %s (once) ...\n", preset.c_str(), dir.c_str());
    std::fflush(stdout);
    const auto tmp = data_dir / (preset + ".partial");
    std::filesystem::remove_all(tmp);
    std::filesystem::create_directories(data_dir);
    io::write_plotfile(gen::make_preset(preset), tmp);
    std::filesystem::remove_all(dir);
    std::filesystem::rename(tmp, dir);
  }
  return dir;
}

// 0: the device has no pipeline-statistics queries.
std::optional<double> fragments_of(const vk::SliceRenderStats& s) {
  if (s.fragments > 0) return static_cast<double>(s.fragments);
  return std::nullopt;
}

// The default view rotated by `degrees` about the z axis through the domain centre.
render::Camera orbit(const amr::Hierarchy& h, int w, int hgt, double degrees) {
  render::Camera c = render::Camera::default_view(h.prob_lo, h.prob_hi, w, hgt);
  const double a = degrees * std::numbers::pi / 180.0;
  const render::Vec3 d = c.eye - c.center;
  c.eye = c.center + render::Vec3{d[0] * std::cos(a) - d[1] * std::sin(a),
                                  d[0] * std::sin(a) + d[1] * std::cos(a), d[2]};
  return c;
}

std::string rate(double per_s) {
  char buf[32];
  if (per_s >= 1e9)
    std::snprintf(buf, sizeof buf, "%.2f G", per_s / 1e9);
  else if (per_s >= 1e6)
    std::snprintf(buf, sizeof buf, "%.1f M", per_s / 1e6);
  else if (per_s >= 1e3)
    std::snprintf(buf, sizeof buf, "%.1f k", per_s / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.0f", per_s);
  return buf;
}

void bench_render(const BenchRenderOptions& o) {
  if (o.repeats < 1) throw DataError("--repeats: expected at least 1");
  const render::Sampling sampling = render::parse_sampling(o.sampling);
  std::vector<std::pair<int, int>> sizes;
  for (const auto& s : split(o.sizes)) {
    int w = 0, h = 0;
    parse_size(s, "--sizes", w, h);
    sizes.emplace_back(w, h);
  }
  vk::ContextOptions co;
  co.device = o.device;
  vk::Context ctx(co);
  const vk::DeviceInfo& dev = ctx.device();
  std::printf("device: %s (%s, %s)\n", dev.name.c_str(), vk::to_string(dev.kind),
              dev.driver_info.c_str());
  const bool cpu_device = dev.kind == vk::DeviceKind::Cpu;

  for (const auto& preset : split(o.presets)) {
    // A preset name is generated into --data-dir once; anything else is a data set path.
    const auto names = gen::preset_names();
    const bool is_preset = std::find(names.begin(), names.end(), preset) != names.end();
    const auto dir = is_preset ? plotfile_of(o.data_dir, preset) : std::filesystem::path(preset);
    const amr::Hierarchy probe = io::open_dataset(dir.string());
    std::printf("\n### `%s` (%d levels, %lld grids, %lld cells), dvr, %s, rgba16f (with the "
                "default float16 remedy), default view orbiting, "
                "on %s\n\n",
                preset.c_str(), probe.num_levels(), static_cast<long long>(probe.num_grids()),
                static_cast<long long>(probe.num_cells()), render::to_string(sampling),
                dev.name.c_str());
    std::printf("| max level | size | patches drawn (skipped, culled) | multi-draws | slices | "
                "fragments | initial "
                "frame (s) | transient median of %d (s) | transient frames/s | slices/s | "
                "fragments/s | grid images, of which ghost layers (MiB) | exact CPU "
                "renderer, render stage (s) | target |\n",
                o.repeats);
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int level = 0; level <= probe.finest_level(); ++level) {
      for (const auto& [size, size_h] : sizes) {
        const auto t0 = Clock::now();
        const amr::Hierarchy h = io::open_dataset(dir.string());
        render::FrameDescription f;
        f.width = size;
        f.height = size_h;
        f.max_level = level;
        f.sampling = sampling;
        f.camera = orbit(h, size, size_h, 0.0);
        const render::ResolvedFrame rf0 = render::resolve(f, h);
        const spatial::KdTree tree = render::frame_tree(h, rf0);
        // The slicer `render` runs by default (render::RendererSettings{}), plus the bench's own
        // counters.
        vk::SliceRendererOptions so = vk::slicer_options(render::RendererSettings{});
        so.count_fragments = true;
        so.draw_group = o.draw_group;
        vk::SliceRenderer slicer(ctx, h, so);
        vk::SliceRenderStats st0;
        (void)slicer.render(tree, rf0, &st0);
        const double initial = secs(t0);

        std::vector<double> times;
        vk::SliceRenderStats st;
        double slices = 0.0, fragments = 0.0;
        bool counted = true;
        for (int k = 0; k <= o.repeats; ++k) { // k = 0: warm-up
          render::ResolvedFrame rf = rf0;
          rf.desc.camera = orbit(h, size, size_h, 3.0 * (k + 1));
          const auto t = Clock::now();
          (void)slicer.render(tree, rf, &st);
          const double dt = secs(t);
          if (k == 0) continue;
          times.push_back(dt);
          slices += static_cast<double>(st.slices);
          const auto fr = fragments_of(st);
          counted = counted && fr.has_value();
          if (fr) fragments += *fr;
        }
        const double med = median(times);
        double total = 0.0;
        for (double t : times)
          total += t;

        std::string target;
        const bool full = level == probe.finest_level();
        // The exact CPU renderer on the last timed view, at full quality only (the issue's
        // comparison), in the same run.
        std::string cpu = "";
        if (full && o.cpu) {
          render::ResolvedFrame rf = rf0;
          rf.desc.camera = orbit(h, size, size_h, 3.0 * (o.repeats + 1));
          const auto r =
              render::render_cpu(h, tree, rf.desc, render::cpu_options(render::RendererSettings{}));
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.3f", r.stats.seconds_render);
          cpu = buf;
          if (preset == "cluster")
            target = std::string("slicer no slower than the CPU renderer: ") +
                     (med <= r.stats.seconds_render ? "**met**" : "**missed**");
        }
        if (preset == "bubble" && level == 1 && size == 512 && size_h == 512)
          target = std::string(cpu_device ? "lavapipe: " : "") +
                   "≥ 5 frames/s: " + (1.0 / med >= 5.0 ? "**met**" : "**missed**");
        if (preset == "bubble" && full && cpu_device)
          target = std::string("full-quality still frame < 2 s: ") +
                   (med < 2.0 ? "**met**" : "**missed**") + " (initial " +
                   (initial < 2.0 ? "< 2 s" : "≥ 2 s") + ")";
        if (preset == "bubble" && full && !cpu_device && size == 1024 && size_h == 1024)
          target =
              std::string("GPU: ≥ 60 frames/s: ") + (1.0 / med >= 60.0 ? "**met**" : "**missed**");
        std::printf(
            "| %d | %dx%d | %d (%d, %d) | %d | %llu | %s | %.3f | %.4f | %.1f | %s | %s | %.1f, "
            "%.1f | %s | %s |\n",
            level, size, size_h, st.patches_drawn, st.patches_skipped, st.patches_culled,
            st.draw_groups, static_cast<unsigned long long>(st.slices),
            counted ? rate(fragments / static_cast<double>(times.size())).c_str() : "not counted",
            initial, med, 1.0 / med, rate(slices / total).c_str(),
            counted ? rate(fragments / total).c_str() : "not counted",
            static_cast<double>(st.bytes_resident) / 1048576.0,
            static_cast<double>(st.bytes_ghost) / 1048576.0, cpu.c_str(), target.c_str());
        std::fflush(stdout);
      }
    }
  }
}

#endif

} // namespace

void add_bench_render_command(CLI::App& bench) {
  auto o = std::make_shared<BenchRenderOptions>();
  auto* cmd =
      bench.add_subcommand("render", "Vulkan slicer frame times per preset, max level and size");
  cmd->add_option(
         "--presets", o->presets,
         "comma-separated presets (small, bubble, cluster, deep, constant) or data set paths")
      ->capture_default_str();
  cmd->add_option("--sizes", o->sizes, "comma-separated image sizes, N (square) or WxH")
      ->capture_default_str();
  cmd->add_option("--repeats", o->repeats,
                  "transient frames timed (median reported) after one warm-up")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--device", o->device,
                  "Vulkan device: index or name substring (default: the best one)");
  cmd->add_flag("!--no-cpu", o->cpu,
                "skip the exact CPU renderer's timing beside the full-quality rows");
  cmd->add_option("--data-dir", o->data_dir, "where generated plotfiles are kept")
      ->capture_default_str();
  cmd->add_option("--sampling", o->sampling,
                  "nearest or linear (linear frames upload each grid with its ghost layer)")
      ->capture_default_str();
  cmd->add_option("--draw-group", o->draw_group,
                  "patches per multi-draw (0: the renderer's default; 1: one draw per patch, to "
                  "measure what "
                  "grouping saves)")
      ->capture_default_str();
  cmd->callback([o] {
#ifdef AMRVR_WITH_VULKAN
    bench_render(*o);
#else
    (void)o;
    throw DataError(
        "bench render: amrvr was built without Vulkan (configure with -DAMRVR_WITH_VULKAN=ON)");
#endif
  });
}

} // namespace amrvr::app

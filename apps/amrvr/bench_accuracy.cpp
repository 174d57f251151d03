// amrvr bench accuracy: what accuracy costs in time (issue 7). The Vulkan slicer's settings are
// swept one axis at a time around a default point, plus a grid over the two axes that matter
// most (samples per cell × max level); every point is timed (median of repeated frames after a
// warm-up, on the named device) and compared with the exact CPU renderer at the same max level and
// with the exact full-hierarchy image (RMSE, max abs, PSNR on premultiplied RGBA, peak 1). The
// exact CPU renderer itself is a point of each max level too. Writes accuracy.csv, accuracy.md
// and accuracy.svg (error against time, log-log, Pareto front in red) into --out-dir.
//
// Not the full cross product: on lavapipe that is hours; the one-axis sweeps and the small grid
// answer "which setting is worth its cost" in minutes.
#include "bench_accuracy.hpp"
#include "bench_stats.hpp"
#include "option_parsing.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/svg_plot.hpp"
#include "render/cpu_renderer.hpp"
#include "render/level_of_detail.hpp"
#include "render/renderer_settings.hpp"
#include "spatial/kd_tree.hpp"
#ifdef AMRVR_WITH_VULKAN
#include "vk/context.hpp"
#include "vk/renderer_settings.hpp"
#include "vk/slice_renderer.hpp"
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace amrvr::app {
namespace {

using Clock = std::chrono::steady_clock;

struct ErrorStats {
  double rmse = 0.0, max_abs = 0.0, psnr = 0.0;
};

ErrorStats compare(const render::Image& a, const render::Image& b) {
  AMRVR_ASSERT(a.width == b.width && a.height == b.height);
  ErrorStats e;
  double sum = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    const double d = std::abs(a.rgba[i] - b.rgba[i]);
    e.max_abs = std::max(e.max_abs, d);
    sum += d * d;
  }
  const double mse = sum / static_cast<double>(std::max<std::size_t>(1, a.rgba.size()));
  e.rmse = std::sqrt(mse);
  e.psnr = mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
  return e;
}

// One measured setting.
struct Point {
  std::string group; // which sweep it belongs to (default, spc, target, ...)
  std::string renderer = "vulkan";
  double spc = 1.0;
  std::string target = "rgba16f";
  render::Sampling sampling = render::Sampling::Nearest;
  int max_level = 0;
  int size = 512;
  bool half = false;
  std::string segments = "-"; // exact, classic, cells, preintegrated: the slicer's setting
  double lod = 0.0;           // level of detail, pixels (0: every level); never on the front
  // results
  double ms = 0.0, gpu_ms = 0.0;
  ErrorStats vs_level, vs_full;
  std::uint64_t slices = 0;
  bool pareto = false;
};

std::string key(const Point& p) {
  std::ostringstream s;
  s << p.renderer << '|' << p.spc << '|' << p.target << '|' << static_cast<int>(p.sampling) << '|'
    << p.max_level << '|' << p.size << '|' << p.half << '|' << p.segments << '|' << p.lod;
  return s.str();
}

// The exact CPU renderer as `render --renderer cpu --threads N` runs it.
render::CpuRenderOptions exact_cpu(int threads) {
  render::RendererSettings s;
  s.threads = threads;
  return render::cpu_options(s);
}

#ifdef AMRVR_WITH_VULKAN
void set_segments(vk::SliceRendererOptions& o, const std::string& s) {
  if (s != "-") o.segments = render::parse_slice_segments(s, "bench accuracy: segments");
}
// Every segment setting, each a row of the emission table.
constexpr render::SliceSegments kBenchSegments[] = {
    render::SliceSegments::Exact, render::SliceSegments::Classic, render::SliceSegments::Cells};
#endif

std::string tick_label(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Error (RMSE vs the full-hierarchy exact image) against frame time, log-log, the Pareto front
// joined in red.
void write_plot(const std::filesystem::path& path, const std::vector<Point>& pts,
                const std::string& title) {
  io::LogLogPlot plot;
  plot.title = title;
  plot.x_label = "frame time (ms)";
  plot.y_label = "RMSE vs full-hierarchy exact image (0 plotted at 1e-7)";
  plot.y_floor = 1e-7;
  io::PlotSeries vulkan{.name = "Vulkan slicer", .color = "#2858c8", .points = {}};
  io::PlotSeries cpu{.name = "exact CPU renderer", .color = "#149638", .points = {}};
  io::PlotSeries front{.name = "Pareto front",
                       .color = "#dc1e1e",
                       .points = {},
                       .radius = 7.0,
                       .ring = true,
                       .line = true};
  for (const auto& p : pts) {
    if (!(p.ms > 0)) continue;
    (p.renderer == "cpu" ? cpu : vulkan).points.emplace_back(p.ms, p.vs_full.rmse);
    if (p.pareto) front.points.emplace_back(p.ms, p.vs_full.rmse);
  }
  plot.series = {std::move(vulkan), std::move(cpu), std::move(front)};
  io::write_svg(path, plot);
}

void mark_pareto(std::vector<Point>& pts) {
  // Lower time and lower error (vs the full-hierarchy image) are both better; a point is on the
  // front if no other point is at least as good in both and better in one.
  for (auto& p : pts) {
    p.pareto = true;
    for (const auto& q : pts) {
      if (&q == &p) continue;
      const bool no_worse = q.ms <= p.ms && q.vs_full.rmse <= p.vs_full.rmse;
      const bool better = q.ms < p.ms || q.vs_full.rmse < p.vs_full.rmse;
      if (no_worse && better) {
        p.pareto = false;
        break;
      }
    }
  }
}

// Issue 17: how far the slicer's raw emission integral (∫ f ds, rgba32f, nearest, 1 sample per
// cell) is from the exact one, along an axis (where every slice plane lies on cell faces, so a
// sample at the plane is a left Riemann sum) and in the default oblique perspective view; and what
// each opacity-segment setting costs there. Errors are relative to the exact image's peak
// integral, so they read as fractions of the brightest pixel.
struct EmissionRow {
  std::string view, segments;
  double ms = 0.0, max_rel = 0.0, rms_rel = 0.0;
};

#ifdef AMRVR_WITH_VULKAN
std::vector<EmissionRow> emission_rows(const amr::Hierarchy& h, vk::Context& ctx,
                                       const BenchAccuracyOptions& o, int size, int repeats) {
  const spatial::KdTree tree = spatial::KdTree::build(h, h.finest_level());
  const amr::Vec3d centre = 0.5 * (h.prob_lo + h.prob_hi);
  const amr::Vec3d ext = h.prob_hi - h.prob_lo;
  const std::pair<const char*, render::Camera> views[] = {
      {"along -z, orthographic",
       render::Camera::orthographic(centre, {0, 0, -1}, {0, 1, 0}, std::max(ext[0], ext[1]),
                                    std::max(ext[0], ext[1]))},
      {"oblique, perspective", render::Camera::default_view(h.prob_lo, h.prob_hi, size, size)}};
  std::vector<EmissionRow> rows;
  for (const auto& [view, cam] : views) {
    render::FrameDescription f;
    f.width = f.height = size;
    f.mode = render::RenderMode::Emission;
    f.camera = cam;
    const render::ResolvedFrame rf = render::resolve(f, h);
    const render::Image exact = render::render_cpu(h, tree, rf, {.threads = o.threads}).image;
    double peak = 0.0;
    for (std::size_t i = 0; i < exact.rgba.size(); i += 4)
      peak = std::max(peak, exact.rgba[i]);
    for (const auto segments : kBenchSegments) {
      vk::SliceRendererOptions so;
      so.target = render::TargetFormat::Rgba32f;
      so.segments = segments;
      vk::SliceRenderer slicer(ctx, h, so);
      (void)slicer.render(tree, rf); // warm-up: uploads, pipelines
      std::vector<double> wall;
      render::Image img;
      for (int r = 0; r < repeats; ++r) {
        const auto t0 = Clock::now();
        img = slicer.render(tree, rf);
        wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count() * 1e3);
      }
      EmissionRow row{.view = view, .segments = render::to_string(segments), .ms = median(wall)};
      double sum = 0.0;
      std::size_t n = 0;
      for (std::size_t i = 0; i < img.rgba.size(); i += 4, ++n) {
        const double d = std::abs(img.rgba[i] - exact.rgba[i]) / peak;
        row.max_rel = std::max(row.max_rel, d);
        sum += d * d;
      }
      row.rms_rel = std::sqrt(sum / static_cast<double>(std::max<std::size_t>(1, n)));
      std::printf("  emission %-24s %-8s %9.1f ms  max %.2e  rms %.2e (of the peak)\n", view,
                  row.segments.c_str(), row.ms, row.max_rel, row.rms_rel);
      std::fflush(stdout);
      rows.push_back(row);
    }
  }
  return rows;
}
#endif

void write_emission_table(std::ostream& md, const std::vector<EmissionRow>& rows,
                          const std::string& dataset, const std::string& device, int size) {
  md << "\nRaw emission (∫ f ds) of " << dataset << " on " << device << ", " << size << "², "
     << "rgba32f, nearest, spc 1, against the exact CPU renderer; errors relative to its peak\n\n";
  md << "| view | segments | frame ms | max abs / peak | RMS / peak |\n|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    char b[256];
    std::snprintf(b, sizeof b, "| %s | %s | %.0f | %.2e | %.2e |\n", r.view.c_str(),
                  r.segments.c_str(), r.ms, r.max_rel, r.rms_rel);
    md << b;
  }
}

} // namespace

void bench_accuracy(const BenchAccuracyOptions& o) {
  const auto t_start = Clock::now();
  const amr::Hierarchy h = io::open_dataset(o.dataset);
  const int finest = h.finest_level();
  std::filesystem::create_directories(o.out_dir);
  const int repeats = o.quick ? 1 : o.repeats;
  const int default_size = o.quick ? 128 : 512;
  const std::vector<int> sizes =
      o.quick ? std::vector<int>{64, 128, 256} : std::vector<int>{256, 512, 1024};
  const std::vector<double> spcs =
      o.quick ? std::vector<double>{0.5, 1, 2} : std::vector<double>{0.25, 0.5, 1, 2, 4, 8};

  // The default point: what `amrvr render --renderer vulkan` does by default.
  Point def;
  def.group = "default";
  def.max_level = finest;
  def.size = default_size;
#ifdef AMRVR_WITH_VULKAN
  constexpr bool with_slicer = true;
  def.segments = "exact";
#else
  constexpr bool with_slicer = false;
#endif
  std::vector<Point> pts;
  std::map<std::string, std::size_t> seen;
  auto add = [&](Point p, const std::string& group) {
    p.group = group;
    const auto k = key(p);
    if (seen.count(k) != 0) return;
    seen[k] = pts.size();
    pts.push_back(p);
  };
  add(def, "default");
  for (const double s : spcs)
    for (int l = 0; l <= finest; ++l) {
      Point p = def;
      p.spc = s;
      p.max_level = l;
      add(p, "spc x level");
    }
  for (const std::string t : {"rgba8", "rgba16f", "rgba32f"}) {
    Point p = def;
    p.target = t;
    add(p, "target");
  }
  {
    Point p = def;
    p.sampling = render::Sampling::Linear;
    add(p, "sampling");
    p = def;
    p.half = true;
    add(p, "volume precision");
  }
  for (const int s : sizes) {
    Point p = def;
    p.size = s;
    add(p, "size");
  }
  if (with_slicer) {
    Point p = def;
    p.segments = "classic";
    add(p, "segments");
    p.segments = "cells";
    add(p, "segments");
    // Pre-integration is for linear sampling: beside the "sampling" row (linear, exact segments).
    p.segments = "preintegrated";
    p.sampling = render::Sampling::Linear;
    add(p, "segments");
  }
  // Level of detail (issue 15) for both renderers: its error against the full hierarchy and its
  // time. The sweep is named by its pixels, since accuracy.csv has no column for it.
  for (const double px : o.quick ? std::vector<double>{1, 4} : std::vector<double>{0.5, 1, 2, 4}) {
    char name[32];
    std::snprintf(name, sizeof name, "lod %g px", px);
    Point p = def;
    p.lod = px;
    if (with_slicer) add(p, name);
    p.renderer = "cpu";
    p.target = "-";
    p.segments = "-";
    p.spc = 0;
    add(p, name);
  }
  // The exact CPU renderer at every level (its error against itself is 0 at its own level).
  for (int l = 0; l <= finest; ++l) {
    Point p = def;
    p.renderer = "cpu";
    p.target = "-";
    p.segments = "-";
    p.spc = 0;
    p.max_level = l;
    add(p, "cpu exact");
  }

  // Exact CPU references per (max level, size, sampling), cached; kd-trees per level.
  std::map<int, std::unique_ptr<spatial::KdTree>> trees;
  auto tree_for = [&](int l) -> const spatial::KdTree& {
    auto& t = trees[l];
    if (!t) t = std::make_unique<spatial::KdTree>(spatial::KdTree::build(h, l));
    return *t;
  };
  std::map<std::tuple<int, int, int>, std::pair<render::Image, double>> refs;
  auto frame_for = [&](const Point& p) {
    render::FrameDescription f;
    f.width = f.height = p.size;
    f.sampling = p.sampling;
    f.max_level = p.max_level;
    f.samples_per_cell = p.spc > 0 ? p.spc : 1.0;
    return render::resolve(f, h);
  };
  // The TF and camera must be the same for every point: resolve picks them from the full
  // hierarchy's range and the domain, which do not depend on the max level... except the range,
  // so it is fixed from the finest frame.
  const render::ResolvedFrame base = [&] {
    Point p = def;
    return frame_for(p);
  }();
  auto resolved = [&](const Point& p) {
    render::ResolvedFrame rf = frame_for(p);
    rf.desc.tf = base.desc.tf;
    render::FrameDescription d = rf.desc;
    d.camera = render::Camera::default_view(h.prob_lo, h.prob_hi, p.size, p.size);
    rf.desc.camera = d.camera;
    rf.desc.lod_pixels = p.lod;
    return rf;
  };
  // Level-of-detail points get their camera's tree (built once a point, outside the timing).
  std::unique_ptr<spatial::KdTree> lod_tree;
  auto point_tree = [&](const Point& p) -> const spatial::KdTree& {
    if (!(p.lod > 0)) return tree_for(p.max_level);
    lod_tree = std::make_unique<spatial::KdTree>(render::frame_tree(h, resolved(p)));
    return *lod_tree;
  };
  auto reference = [&](int level, int size,
                       render::Sampling s) -> const std::pair<render::Image, double>& {
    const auto k = std::make_tuple(level, size, static_cast<int>(s));
    auto it = refs.find(k);
    if (it != refs.end()) return it->second;
    Point p = def;
    p.max_level = level;
    p.size = size;
    p.sampling = s;
    const auto rf = resolved(p);
    std::vector<double> times;
    render::Image img;
    for (int r = 0; r < std::max(1, repeats); ++r) {
      const auto t0 = Clock::now();
      auto res = render::render_cpu(h, tree_for(level), rf, exact_cpu(o.threads));
      times.push_back(std::chrono::duration<double>(Clock::now() - t0).count() * 1e3);
      img = std::move(res.image);
    }
    return refs.emplace(k, std::make_pair(std::move(img), median(times))).first->second;
  };

  std::string device = "cpu only";
#ifdef AMRVR_WITH_VULKAN
  std::unique_ptr<vk::Context> ctx;
  try {
    vk::ContextOptions co;
    co.device = o.device;
    ctx = std::make_unique<vk::Context>(co);
    device = ctx->device().name;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: %s; measuring the CPU renderer only\n", e.what());
  }
#endif
  std::printf("bench accuracy: %s, %d levels, device %s, default %dx%d spc 1 rgba16f nearest "
              "float32 max level %d%s\n",
              h.name.c_str(), finest + 1, device.c_str(), default_size, default_size, finest,
              with_slicer ? " exact segments" : " (built without Vulkan: CPU renderer only)");
  std::fflush(stdout);

  std::vector<EmissionRow> emission;
#ifdef AMRVR_WITH_VULKAN
  if (ctx) emission = emission_rows(h, *ctx, o, default_size, repeats);
#endif
  if (o.emission_only) pts.clear();

  for (auto& p : pts) {
    const auto& ref_level = reference(p.max_level, p.size, p.sampling);
    const auto& ref_full = reference(finest, p.size, p.sampling);
    render::Image img;
    if (p.renderer == "cpu" && p.lod > 0) {
      const auto rf = resolved(p);
      const spatial::KdTree& tree = point_tree(p);
      std::vector<double> times;
      for (int r = 0; r < std::max(1, repeats); ++r) {
        const auto t0 = Clock::now();
        auto res = render::render_cpu(h, tree, rf, exact_cpu(o.threads));
        times.push_back(std::chrono::duration<double>(Clock::now() - t0).count() * 1e3);
        img = std::move(res.image);
      }
      p.ms = median(times);
    } else if (p.renderer == "cpu") {
      img = ref_level.first;
      p.ms = ref_level.second;
    } else {
#ifdef AMRVR_WITH_VULKAN
      if (!ctx) continue;
      render::RendererSettings rs;
      rs.target = render::parse_target_format(p.target, "bench accuracy: target");
      rs.volume_precision = p.half ? render::VolumePrecision::Half : render::VolumePrecision::Float;
      rs.float16_remedy = render::Float16Remedy::Off; // each point measures the target it names
      vk::SliceRendererOptions so = vk::slicer_options(rs);
      set_segments(so, p.segments);
      vk::SliceRenderer slicer(*ctx, h, so);
      const auto rf = resolved(p);
      const auto& tree = point_tree(p);
      (void)slicer.render(tree, rf); // warm-up: uploads, pipelines
      std::vector<double> wall, gpu;
      for (int r = 0; r < repeats; ++r) {
        vk::SliceRenderStats st;
        const auto t0 = Clock::now();
        img = slicer.render(tree, rf, &st);
        wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count() * 1e3);
        gpu.push_back(st.seconds_gpu * 1e3);
        p.slices = st.slices;
      }
      p.ms = median(wall);
      p.gpu_ms = median(gpu);
#else
      continue;
#endif
    }
    p.vs_level = compare(img, ref_level.first);
    p.vs_full = compare(img, ref_full.first);
    std::printf("  %-16s %-6s spc %-4g %-7s %-7s L%d %4d² %-5s %-7s %9.1f ms  rmse %.2e / %.2e  "
                "max %.2e / %.2e\n",
                p.group.c_str(), p.renderer.c_str(), p.spc, p.target.c_str(),
                render::to_string(p.sampling), p.max_level, p.size, p.half ? "half" : "float",
                p.segments.c_str(), p.ms, p.vs_level.rmse, p.vs_full.rmse, p.vs_level.max_abs,
                p.vs_full.max_abs);
    std::fflush(stdout);
  }
  std::erase_if(pts, [](const Point& p) { return !(p.ms > 0); });
  // The Pareto front is drawn over the points of the default image size only (a smaller image is
  // faster and "closer" to its own smaller reference, which is not a fair comparison).
  std::vector<Point> same_size;
  for (const auto& p : pts)
    if (p.size == default_size && !(p.lod > 0)) same_size.push_back(p);
  mark_pareto(same_size);
  for (auto& p : pts)
    for (const auto& q : same_size)
      if (key(p) == key(q)) p.pareto = q.pareto;

  const auto md_path = o.out_dir / "accuracy.md";
  if (o.emission_only) {
    std::ofstream md(md_path);
    write_emission_table(md, emission, o.dataset, device, default_size);
    std::printf("wrote %s in %.0f s\n", md_path.c_str(),
                std::chrono::duration<double>(Clock::now() - t_start).count());
    return;
  }
  const auto csv_path = o.out_dir / "accuracy.csv";
  {
    std::ofstream csv(csv_path);
    csv << "group,renderer,device,samples_per_cell,target,sampling,max_level,size,volume_precision,"
           "segments,"
           "frame_ms,gpu_ms,slices,rmse_vs_level,max_abs_vs_level,psnr_vs_level,rmse_vs_full,max_"
           "abs_vs_full,"
           "psnr_vs_full,pareto\n";
    for (const auto& p : pts)
      csv << p.group << ',' << p.renderer << ',' << '"' << (p.renderer == "cpu" ? "cpu" : device)
          << '"' << ',' << p.spc << ',' << p.target << ',' << render::to_string(p.sampling) << ','
          << p.max_level << ',' << p.size << ',' << (p.half ? "float16" : "float32") << ','
          << p.segments << ',' << p.ms << ',' << p.gpu_ms << ',' << p.slices << ','
          << p.vs_level.rmse << ',' << p.vs_level.max_abs << ',' << p.vs_level.psnr << ','
          << p.vs_full.rmse << ',' << p.vs_full.max_abs << ',' << p.vs_full.psnr << ','
          << (p.pareto ? 1 : 0) << '\n';
    if (!csv) throw std::runtime_error(csv_path.string() + ": cannot write");
  }
  {
    std::ofstream md(md_path);
    md << "`amrvr bench accuracy --dataset " << o.dataset << (o.quick ? " --quick" : "") << "` on "
       << device
       << "; error vs the exact CPU renderer at the same max level / at the full hierarchy "
          "(premultiplied RGBA); frame = median of "
       << repeats << " after a warm-up; * = Pareto front (at " << default_size << "²)\n\n";
    md << "| sweep | renderer | spc | target | sampling | max level | size | volume | segments | "
          "frame ms | "
          "RMSE (level) | max abs (level) | RMSE (full) | max abs (full) | PSNR full dB | |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : pts) {
      char b[512];
      std::snprintf(b, sizeof b,
                    "| %s | %s | %s | %s | %s | %d | %d² | %s | %s | %.0f | %.2e | %.2e | %.2e | "
                    "%.2e | %.1f | %s |\n",
                    p.group.c_str(), p.renderer.c_str(),
                    p.renderer == "cpu" ? "exact" : tick_label(p.spc).c_str(), p.target.c_str(),
                    render::to_string(p.sampling), p.max_level, p.size,
                    p.half ? "float16" : "float32", p.segments.c_str(), p.ms, p.vs_level.rmse,
                    p.vs_level.max_abs, p.vs_full.rmse, p.vs_full.max_abs,
                    std::min(p.vs_full.psnr, 999.0), p.pareto ? "*" : "");
      md << b;
    }
    write_emission_table(md, emission, o.dataset, device, default_size);
  }
  write_plot(o.out_dir / "accuracy.svg", pts,
             "amrvr bench accuracy: " + o.dataset + " on " + device);
  std::printf("wrote %s, %s, %s in %.0f s\n", csv_path.c_str(), md_path.c_str(),
              (o.out_dir / "accuracy.svg").c_str(),
              std::chrono::duration<double>(Clock::now() - t_start).count());
}

} // namespace amrvr::app

namespace amrvr::app {

void add_bench_accuracy_command(CLI::App& bench) {
  auto o = std::make_shared<BenchAccuracyOptions>();
  auto* cmd = bench.add_subcommand(
      "accuracy",
      "Accuracy against time of the Vulkan slicer's settings, vs the exact CPU renderer "
      "(CSV, Markdown table, SVG plot with the Pareto front)");
  cmd->add_option("--dataset", o->dataset, kDatasetHelp)->capture_default_str();
  auto format = std::make_shared<std::string>();
  add_format_option(*cmd, *format);
  cmd->add_option("--out-dir", o->out_dir, "where accuracy.csv, accuracy.md and accuracy.svg go")
      ->capture_default_str();
  cmd->add_flag("--quick", o->quick, "small images (64..256), spc 0.5..2, one repeat: a smoke run");
  cmd->add_flag("--emission-only", o->emission_only,
                "only the raw-emission table (axis and oblique view, every segment setting)");
  cmd->add_option("--repeats", o->repeats, "timed frames per point after a warm-up (median)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--threads", o->threads, "CPU renderer threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--device", o->device, "Vulkan device: index or name substring");
  cmd->callback([o, format] {
    o->dataset = dataset_spec(o->dataset, *format);
    bench_accuracy(*o);
  });
}

} // namespace amrvr::app

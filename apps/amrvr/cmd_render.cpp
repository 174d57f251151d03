// amrvr render DATASET --out IMG.png [--raw IMG.npy]: one frame of a data set (plotfile directory
// or preset:NAME[:SEED]) with the CPU reference renderer (the Vulkan one when it is built).
// The options translate into a render::FrameDescription; all meaning lives in engine/render.
#include "commands.hpp"
#include "option_parsing.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/image.hpp"
#include "render/cpu_renderer.hpp"
#include "render/frame.hpp"
#include "spatial/kd_tree.hpp"
#ifdef AMRVR_WITH_VULKAN
#include "vk/slice_renderer.hpp"
#endif

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace amrvr::app {

namespace {

// Vec3 is std::array, so ADL does not find render's vector operators.
using render::operator+;
using render::operator-;
using render::operator*;

struct RenderOptions {
  std::string dataset;
  std::string out, raw;
  std::string size = "512x512";
  std::string eye, center, up, dir;
  double fov = 30.0;
  bool ortho = false;
  double width = 0.0, height = 0.0;
  std::string mode = "dvr", sampling = "nearest";
  std::string tf, tf_range, tf_scale;
  double tf_opacity = 0.2;
  std::string field;
  int max_level = -1;
  double samples_per_cell = 1.0;
  double reference_length = 0.0;
  std::string renderer = "cpu";
  std::string target = "rgba16f"; // Vulkan render target format
  std::string device;             // Vulkan device index or name substring
  std::string volume_precision = "float";
  double gpu_memory_budget_mib = 1024.0;
  int threads = 0;
  std::string cpu_integration = "exact";
  int linear_steps = 8;
  std::string background = "0,0,0";
  bool quiet = false;
};

void parse_size(const std::string& s, int& w, int& h) {
  const auto x = s.find('x');
  auto parse_int = [&](const std::string& t) {
    std::size_t used = 0;
    long v = 0;
    try {
      v = std::stol(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != t.size() || v < 1 || v > 65536)
      throw DataError("--size: expected WxH with sizes in 1..65536, got '" + s + "'");
    return static_cast<int>(v);
  };
  if (x == std::string::npos) {
    w = h = parse_int(s);
  } else {
    w = parse_int(s.substr(0, x));
    h = parse_int(s.substr(x + 1));
  }
}

render::TfScale parse_scale(const std::string& s) {
  if (s == "linear") return render::TfScale::Linear;
  if (s == "log") return render::TfScale::Log;
  throw DataError("--tf-scale: expected linear or log, got '" + s + "'");
}

void run_render(const RenderOptions& o) {
  if (o.out.empty() && o.raw.empty()) throw DataError("render: give --out IMG.png and/or --raw IMG.npy");
#ifndef AMRVR_WITH_VULKAN
  if (o.renderer == "vulkan")
    throw DataError("--renderer vulkan: amrvr was built without Vulkan (configure with -DAMRVR_WITH_VULKAN=ON)");
#endif
  if (o.renderer != "cpu" && o.renderer != "vulkan") throw DataError("--renderer: expected cpu or vulkan, got '" + o.renderer + "'");

  const auto t0 = std::chrono::steady_clock::now();
  const amr::Hierarchy h = io::open_dataset(o.dataset);
  const auto t1 = std::chrono::steady_clock::now();
  if (h.num_levels() == 0 || h.fields.empty()) throw DataError(h.name + ": no levels or no fields");

  render::FrameDescription f;
  parse_size(o.size, f.width, f.height);
  f.mode = render::parse_render_mode(o.mode);
  f.sampling = render::parse_sampling(o.sampling);
  f.field = o.field;
  f.max_level = o.max_level;
  f.samples_per_cell = o.samples_per_cell;
  f.reference_length = o.reference_length;
  f.background = parse_vec3(o.background, "--background");

  const render::Vec3 dom_center = 0.5 * (h.prob_lo + h.prob_hi);
  const render::Vec3 up = o.up.empty() ? render::Vec3{0, 0, 1} : parse_vec3(o.up, "--up");
  const render::Vec3 center = o.center.empty() ? dom_center : parse_vec3(o.center, "--center");
  if (o.ortho) {
    if (!o.eye.empty()) throw DataError("--eye is for perspective views; --ortho takes --dir");
    const render::Vec3 dir = o.dir.empty() ? render::Vec3{-1.0, -0.8, -0.6} : parse_vec3(o.dir, "--dir");
    const double w = o.width > 0.0 ? o.width : render::length(h.prob_hi - h.prob_lo);
    f.camera = render::Camera::orthographic(center, dir, up, w, o.height);
    f.camera->validate("orthographic camera");
  } else if (!o.eye.empty() || !o.center.empty() || !o.up.empty() || !o.dir.empty()) {
    if (!o.dir.empty()) throw DataError("--dir needs --ortho (perspective views use --eye)");
    if (o.eye.empty()) throw DataError("a perspective camera needs --eye X,Y,Z");
    f.camera = render::Camera::perspective(parse_vec3(o.eye, "--eye"), center, up, o.fov);
    f.camera->validate("perspective camera");
  }

  const int component = h.field_index(o.field.empty() ? h.fields.front() : o.field);
  if (!o.tf.empty()) {
    const bool preset = render::TransferFunction::is_preset(o.tf);
    std::optional<render::TfScale> scale;
    if (!o.tf_scale.empty()) scale = parse_scale(o.tf_scale);
    double lo = 0.0, hi = 0.0;
    if (!o.tf_range.empty()) {
      const auto r = parse_numbers(o.tf_range, 2, "--tf-range");
      lo = r[0];
      hi = r[1];
    } else if (preset) {
      const auto r = render::field_range(h, component, o.max_level);
      lo = r.min;
      hi = r.max;
      if (scale == render::TfScale::Log && lo <= 0.0) lo = hi > 0.0 ? hi * 1e-6 : 1.0;
    }
    if (preset) {
      f.tf = render::TransferFunction::preset(o.tf, lo, hi, scale.value_or(render::TfScale::Linear),
                                              o.tf_opacity);
    } else {
      render::TransferFunction tf = render::TransferFunction::from_file(o.tf);
      if (!o.tf_range.empty() || scale)
        tf = tf.with_range(o.tf_range.empty() ? tf.vmin() : lo, o.tf_range.empty() ? tf.vmax() : hi,
                           scale.value_or(tf.scale()));
      f.tf = std::move(tf);
    }
  }

  const render::ResolvedFrame rf = render::resolve(f, h);
  render::CpuRenderOptions ro;
  ro.threads = o.threads;
  ro.integration = render::parse_cpu_integration(o.cpu_integration);
  ro.linear_steps_per_cell = o.linear_steps;

  // Both renderers' images have one meaning: the same files from either.
  const auto write_outputs = [&](const render::Image& image) {
    if (!o.raw.empty())
      io::write_npy(o.raw, render::to_float32(image),
                    {static_cast<std::size_t>(image.height), static_cast<std::size_t>(image.width), 4});
    if (!o.out.empty())
      io::write_png(o.out, image.width, image.height,
                    render::to_display_rgba8(image, !rf.desc.tf.has_value(), f.background));
  };

  const auto t2 = std::chrono::steady_clock::now();
  const spatial::KdTree tree = spatial::KdTree::build(h, rf.max_level);
  const auto t3 = std::chrono::steady_clock::now();
#ifdef AMRVR_WITH_VULKAN
  if (o.renderer == "vulkan") {
    const vk::TargetFormat target = vk::parse_target_format(o.target);
    vk::ContextOptions co;
    co.device = o.device;
    vk::Context ctx(co);
    if (o.volume_precision != "float" && o.volume_precision != "half")
      throw DataError("--volume-precision: expected float or half, got '" + o.volume_precision + "'");
    if (!(o.gpu_memory_budget_mib > 0.0))
      throw DataError("--gpu-memory-budget: expected a positive number of MiB");
    vk::SliceRenderer slicer(ctx, h,
                             {.target = target,
                              .half_volume = o.volume_precision == "half",
                              .gpu_memory_budget = static_cast<std::uint64_t>(o.gpu_memory_budget_mib * 1048576.0)});
    vk::SliceRenderStats st;
    const render::Image image = slicer.render(tree, rf, &st);
    write_outputs(image);
    if (!o.quiet) {
      std::printf("%s: %dx%d %s/%s/vulkan %s on %s, field %s, max level %d, %d patches drawn (%d skipped), "
                  "%llu slices\n",
                  h.name.c_str(), image.width, image.height, render::to_string(rf.desc.mode),
                  render::to_string(rf.desc.sampling), vk::to_string(target), ctx.device().name.c_str(),
                  rf.desc.field.c_str(), rf.max_level, st.patches_drawn, st.patches_skipped,
                  static_cast<unsigned long long>(st.slices));
      std::printf("time: open %.3f s, kd-tree %.3f s, upload %.3f s, gpu %.3f s, frame %.3f s; %llu bytes uploaded\n",
                  std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t3 - t2).count(),
                  st.seconds_upload, st.seconds_gpu, st.seconds_total,
                  static_cast<unsigned long long>(st.bytes_uploaded));
    }
    return;
  }
#endif
  const render::CpuRenderResult r = render::render_cpu(h, tree, rf, ro);
  write_outputs(r.image);

  if (!o.quiet) {
    const auto secs = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::printf("%s: %dx%d %s/%s/%s, field %s, max level %d, %d patches (%d skipped), "
                "%lld segments, %lld non-finite\n",
                h.name.c_str(), r.image.width, r.image.height, render::to_string(rf.desc.mode),
                render::to_string(rf.desc.sampling), o.cpu_integration.c_str(), rf.desc.field.c_str(),
                rf.max_level, r.stats.patches, r.stats.patches_skipped,
                static_cast<long long>(r.stats.segments),
                static_cast<long long>(r.stats.nonfinite_samples));
    if (r.stats.dropped_segments > 0)
      std::printf("slice mode: %lld patch crossings had no plane\n",
                  static_cast<long long>(r.stats.dropped_segments));
    std::printf("time: open %.3f s, kd-tree %.3f s, data %.3f s, render %.3f s\n", secs(t0, t1),
                secs(t2, t3), r.stats.seconds_load, r.stats.seconds_render);
  }
}

} // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  auto* cmd = app.add_subcommand("render", "Render one frame to PNG and/or a float32 .npy");
  cmd->add_option("dataset", o->dataset, "plotfile directory or preset:NAME[:SEED]")->required();
  cmd->add_option("--out", o->out, "PNG to write (8-bit, background composited)");
  cmd->add_option("--raw", o->raw, ".npy to write: float32 H×W×4 premultiplied RGBA, no background");
  cmd->add_option("--size", o->size, "image size WxH (or N for NxN)")->capture_default_str();
  cmd->add_option("--eye", o->eye, "perspective eye X,Y,Z (world)");
  cmd->add_option("--center", o->center, "look-at point / ortho plane centre X,Y,Z (default: domain centre)");
  cmd->add_option("--up", o->up, "up vector X,Y,Z (default 0,0,1)");
  cmd->add_option("--fov", o->fov, "perspective vertical field of view, degrees")->capture_default_str();
  cmd->add_flag("--ortho", o->ortho, "orthographic view (--center, --dir, --up, --width, --height)");
  cmd->add_option("--dir", o->dir, "ortho view direction X,Y,Z, from the viewer into the scene (default -1,-0.8,-0.6)");
  cmd->add_option("--width", o->width, "ortho view width, world units (default: domain diagonal)");
  cmd->add_option("--height", o->height, "ortho view height (default: width·H/W)");
  cmd->add_option("--mode", o->mode, "dvr, emission or mip")->capture_default_str();
  cmd->add_option("--sampling", o->sampling, "nearest or linear")->capture_default_str();
  std::string presets;
  for (const auto& n : render::TransferFunction::preset_names()) presets += (presets.empty() ? "" : ", ") + n;
  cmd->add_option("--tf", o->tf, "transfer function: a JSON file or a preset (" + presets +
                                     "); none: raw field for emission/mip, viridis for dvr");
  cmd->add_option("--tf-range", o->tf_range, "transfer function value range MIN,MAX (default: the field range for presets, the file's own range for files, whose control points it stretches)");
  cmd->add_option("--tf-scale", o->tf_scale, "linear or log (default: the file's, linear for presets)");
  cmd->add_option("--tf-opacity", o->tf_opacity, "preset opacity at the top of the range, per reference length")
      ->capture_default_str();
  cmd->add_option("--field", o->field, "field to render (default: the first)");
  cmd->add_option("--max-level", o->max_level, "finest level used (default: all)");
  cmd->add_option("--samples-per-cell", o->samples_per_cell, "slice planes per cell of each level")
      ->capture_default_str();
  cmd->add_option("--reference-length", o->reference_length,
                  "path length TF opacities refer to, world units (default: a level-0 cell)");
  cmd->add_option("--renderer", o->renderer, "cpu or vulkan")->capture_default_str();
  cmd->add_option("--target", o->target, "Vulkan render target: rgba16f, rgba8 or rgba32f")->capture_default_str();
  cmd->add_option("--device", o->device, "Vulkan device: index or name substring (default: the best one)");
  cmd->add_option("--volume-precision", o->volume_precision, "Vulkan grid images: float or half")
      ->capture_default_str();
  cmd->add_option("--gpu-memory-budget", o->gpu_memory_budget_mib, "Vulkan grid image budget, MiB")
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "CPU renderer threads (0: all cores)")->capture_default_str();
  cmd->add_option("--cpu-integration", o->cpu_integration,
                  "exact (cell segments) or slice (the GPU slicer's samples)")
      ->capture_default_str();
  cmd->add_option("--linear-steps", o->linear_steps, "exact + linear: sub-steps per cell")
      ->capture_default_str();
  cmd->add_option("--background", o->background, "PNG background R,G,B in [0,1]")->capture_default_str();
  cmd->add_flag("--quiet", o->quiet, "print nothing on success");
  cmd->callback([o] { run_render(*o); });
}

} // namespace amrvr::app

// The frame options (frame_options.hpp): a scene file first, then every option given explicitly
// on the command line (CLI11's count()) overrides it. Options left out keep the scene file's
// value, so `--scene s.json --size 64x64` changes the size and nothing else. Nothing here knows
// which command it serves.
#include "frame_options.hpp"

#include "option_parsing.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/image.hpp"
#include "io/series.hpp"
#include "render/cpu_renderer.hpp"

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

namespace amrvr::app {

struct FrameOptions {
  std::string dataset, format;
  int step = 0;
  double time = 0.0;
  std::string scene, save_scene;
  OutputOptions output;
  // Storage for every frame option; only those given on the command line are applied.
  std::string size, eye, center, up, dir;
  double fov = 30.0;
  bool ortho = false;
  double width = 0.0, height = 0.0;
  std::string mode, sampling, tf, tf_range, tf_scale;
  double tf_opacity = 0.2;
  std::string field;
  int max_level = -1;
  double lod_pixels = 0.0;
  double samples_per_cell = 1.0, reference_length = 0.0;
  std::string background;
  render::RendererSettings renderer; // the numbers and the device; the choices are below
  std::string renderer_name, target, volume_precision, cpu_integration, float16_remedy, segments;
  bool grid_overlay = false;

  CLI::Option* o_grid_overlay = nullptr;
  CLI::Option *o_step = nullptr, *o_time = nullptr;
  CLI::Option *o_dataset = nullptr, *o_size = nullptr, *o_eye = nullptr, *o_center = nullptr,
              *o_up = nullptr, *o_dir = nullptr, *o_fov = nullptr, *o_ortho = nullptr,
              *o_width = nullptr, *o_height = nullptr, *o_mode = nullptr, *o_sampling = nullptr,
              *o_tf = nullptr, *o_tf_range = nullptr, *o_tf_scale = nullptr,
              *o_tf_opacity = nullptr, *o_field = nullptr, *o_max_level = nullptr, *o_lod = nullptr,
              *o_spc = nullptr, *o_ref = nullptr, *o_background = nullptr, *o_renderer = nullptr,
              *o_target = nullptr, *o_device = nullptr, *o_volume_precision = nullptr,
              *o_budget = nullptr, *o_threads = nullptr, *o_cpu_integration = nullptr,
              *o_linear_steps = nullptr, *o_float16_remedy = nullptr, *o_gpu_timeout = nullptr,
              *o_segments = nullptr;
};

namespace {

bool given(const CLI::Option* o) {
  return o != nullptr && o->count() > 0;
}

// The renderer a command line without --renderer (and without a scene naming one) gets.
render::RendererKind default_renderer() {
#ifdef AMRVR_WITH_VULKAN
  return render::RendererKind::Vulkan;
#else
  return render::RendererKind::Cpu;
#endif
}

render::TfScale parse_scale(const std::string& s) {
  if (s == "linear") return render::TfScale::Linear;
  if (s == "log") return render::TfScale::Log;
  throw DataError("--tf-scale: expected linear or log, got '" + s + "'");
}

std::string absolute_path(const std::string& p) {
  if (p.empty()) return p;
  return std::filesystem::absolute(p).lexically_normal().string();
}

// The camera options merged into the scene's camera, option by option.
void apply_camera(const FrameOptions& o, render::Scene& s) {
  const bool any = given(o.o_eye) || given(o.o_center) || given(o.o_up) || given(o.o_dir) ||
                   given(o.o_ortho) || given(o.o_width) || given(o.o_height) || given(o.o_fov);
  if (!any) return;
  std::optional<render::Camera>& cam = s.frame.camera;
  render::CameraFromData& from_data = s.camera_from_data;
  const bool scene_ortho = cam && cam->projection == render::Projection::Orthographic;
  const bool ortho = (given(o.o_ortho) && o.ortho) || (scene_ortho && !given(o.o_eye));
  // Parts any camera keeps from the scene's one.
  render::Vec3 center = cam ? cam->center : render::Vec3{0, 0, 0};
  bool center_from_data = cam ? from_data.center : true;
  render::Vec3 up = cam ? cam->up : render::Vec3{0, 0, 1};
  if (given(o.o_center)) {
    center = parse_vec3(o.center, "--center");
    center_from_data = false;
  }
  if (given(o.o_up)) up = parse_vec3(o.up, "--up");

  if (ortho) {
    if (given(o.o_eye)) throw DataError("--eye is for perspective views; --ortho takes --dir");
    render::Vec3 dir = scene_ortho ? cam->view_dir : render::kDefaultViewDir;
    double width = scene_ortho ? cam->width : 1.0;
    bool width_from_data = scene_ortho ? from_data.width : true;
    double height = scene_ortho ? cam->height : 0.0;
    if (given(o.o_dir)) {
      dir = parse_vec3(o.dir, "--dir");
      if (dir[0] == 0.0 && dir[1] == 0.0 && dir[2] == 0.0)
        throw DataError("--dir: the view direction must not be zero");
    }
    if (given(o.o_width) && o.width > 0.0) {
      width = o.width;
      width_from_data = false;
    } else if (given(o.o_width)) {
      width_from_data = true; // --width 0: the domain diagonal, as without it
    }
    if (given(o.o_height)) height = o.height;
    cam = render::Camera::orthographic(center, dir, up, width, height);
    from_data = {.center = center_from_data, .width = width_from_data};
    cam->validate("orthographic camera"); // the centre does not enter the checks
    return;
  }
  if (given(o.o_dir)) throw DataError("--dir needs --ortho (perspective views use --eye)");
  if (given(o.o_width) || given(o.o_height))
    throw DataError("--width and --height are for orthographic views (--ortho)");
  const bool scene_persp = cam && cam->projection == render::Projection::Perspective;
  if (!given(o.o_eye) && !scene_persp) {
    // --fov alone keeps the default view (which has its own 30° framing), as it always did.
    if (!given(o.o_center) && !given(o.o_up)) return;
    throw DataError("a perspective camera needs --eye X,Y,Z");
  }
  const render::Vec3 eye = given(o.o_eye) ? parse_vec3(o.eye, "--eye") : cam->eye;
  const double fov = given(o.o_fov) ? o.fov : scene_persp ? cam->fov_y_deg : 30.0;
  cam = render::Camera::perspective(eye, center, up, fov);
  from_data = {.center = center_from_data, .width = false};
  if (!center_from_data) cam->validate("perspective camera"); // else frame_of() checks it
}

void apply_tf(const FrameOptions& o, render::Scene& s) {
  if (given(o.o_tf)) {
    render::TfSpec spec;
    if (render::TransferFunction::is_preset(o.tf))
      spec.preset = o.tf;
    else
      spec.file = o.tf; // relative to the working directory; --save-scene makes it absolute
    s.tf = spec;
  }
  const bool tuned = given(o.o_tf_range) || given(o.o_tf_scale) || given(o.o_tf_opacity);
  if (!tuned) return;
  if (!s.tf) {
    // dvr's default is viridis over the field range, so tuning it names that preset; emission and
    // mip without a TF draw the raw field, which has no range or opacity to tune.
    if (s.frame.mode != render::RenderMode::Dvr)
      throw DataError("--tf-range, --tf-scale and --tf-opacity need --tf (emission and mip "
                      "without a transfer function draw the raw field)");
    s.tf.emplace();
    s.tf->preset = "viridis";
  }
  render::TfSpec& t = *s.tf;
  if (given(o.o_tf_range)) {
    const auto r = parse_numbers(o.tf_range, 2, "--tf-range");
    t.range = std::array<double, 2>{r[0], r[1]};
  }
  if (given(o.o_tf_scale)) t.scale = parse_scale(o.tf_scale);
  if (given(o.o_tf_opacity)) {
    if (t.preset.empty())
      throw DataError(
          "--tf-opacity is for preset transfer functions (a file sets its own opacities)");
    if (!(o.tf_opacity >= 0.0 && o.tf_opacity <= 1.0))
      throw DataError("--tf-opacity: expected a value in [0, 1], got " +
                      std::to_string(o.tf_opacity));
    t.opacity = o.tf_opacity;
  }
}

void apply_renderer(const FrameOptions& o, render::RendererSettings& r) {
  // The same parsers and rules as a scene file's "renderer" (render/renderer_settings.hpp).
  if (given(o.o_renderer)) r.name = render::parse_renderer_kind(o.renderer_name, "--renderer");
  if (given(o.o_target)) r.target = render::parse_target_format(o.target, "--target");
  if (given(o.o_device)) r.device = o.renderer.device;
  if (given(o.o_volume_precision))
    r.volume_precision = render::parse_volume_precision(o.volume_precision, "--volume-precision");
  if (given(o.o_budget))
    r.gpu_memory_budget_mib = render::check_gpu_memory_budget_mib(o.renderer.gpu_memory_budget_mib,
                                                                  "--gpu-memory-budget");
  if (given(o.o_gpu_timeout))
    r.gpu_timeout_s = render::check_gpu_timeout_s(o.renderer.gpu_timeout_s, "--gpu-timeout");
  if (given(o.o_threads)) r.threads = render::check_threads(o.renderer.threads, "--threads");
  if (given(o.o_cpu_integration))
    r.cpu_integration = render::parse_cpu_integration(o.cpu_integration, "--cpu-integration");
  if (given(o.o_linear_steps))
    r.linear_steps = render::check_linear_steps(o.renderer.linear_steps, "--linear-steps");
  if (given(o.o_float16_remedy))
    r.float16_remedy = render::parse_float16_remedy(o.float16_remedy, "--float16-remedy");
  if (given(o.o_segments)) r.segments = render::parse_slice_segments(o.segments, "--segments");
}

} // namespace

std::shared_ptr<FrameOptions> add_frame_options(CLI::App& cmd) {
  auto o = std::make_shared<FrameOptions>();
  const render::Scene defaults;
  const render::FrameDescription& fd = defaults.frame;
  o->o_dataset = cmd.add_option("dataset", o->dataset,
                                std::string(kDatasetHelp) + " (default: the --scene file's)");
  add_format_option(cmd, o->format);
  o->o_step = cmd.add_option("--step", o->step, "the step of a time series to draw (default 0)")
                  ->check(CLI::NonNegativeNumber);
  o->o_time = cmd.add_option("--time", o->time,
                             "draw the step of a time series whose time is nearest this");
  cmd.add_option("--scene", o->scene,
                 "scene JSON file (docs/scenes/); options given here override it");
  cmd.add_option("--save-scene", o->save_scene,
                 "write the scene of this command line to a JSON file");
  cmd.add_option("--out", o->output.out, "PNG to write (8-bit, background composited)");
  cmd.add_option("--raw", o->output.raw,
                 ".npy to write: float32 H×W×4 premultiplied RGBA, no background");
  cmd.add_flag("--stats", o->output.stats,
               "print patches drawn and skipped, slices, fragments, bytes and time per stage");
  cmd.add_flag("--quiet", o->output.quiet, "print nothing on success");
  o->o_size = cmd.add_option("--size", o->size, "image size WxH (or N for NxN)")
                  ->default_str(std::to_string(fd.width) + "x" + std::to_string(fd.height));
  o->o_eye = cmd.add_option("--eye", o->eye, "perspective eye X,Y,Z (world)");
  o->o_center = cmd.add_option("--center", o->center,
                               "look-at point / ortho plane centre X,Y,Z (default: domain centre)");
  o->o_up = cmd.add_option("--up", o->up, "up vector X,Y,Z (default 0,0,1)");
  o->o_fov = cmd.add_option("--fov", o->fov, "perspective vertical field of view, degrees")
                 ->capture_default_str();
  o->o_ortho = cmd.add_flag("--ortho", o->ortho,
                            "orthographic view (--center, --dir, --up, --width, --height)");
  o->o_dir = cmd.add_option("--dir", o->dir,
                            "ortho view direction X,Y,Z, from the viewer into the scene (default " +
                                default_view_dir_text() + ")");
  o->o_width = cmd.add_option("--width", o->width,
                              "ortho view width, world units (default: domain diagonal)");
  o->o_height = cmd.add_option("--height", o->height, "ortho view height (default: width·H/W)");
  o->o_mode = cmd.add_option("--mode", o->mode, "dvr, emission or mip")
                  ->default_str(render::to_string(fd.mode));
  o->o_sampling = cmd.add_option("--sampling", o->sampling, "nearest or linear")
                      ->default_str(render::to_string(fd.sampling));
  std::string presets;
  for (const auto& n : render::TransferFunction::preset_names())
    presets += (presets.empty() ? "" : ", ") + n;
  o->o_tf = cmd.add_option("--tf", o->tf,
                           "transfer function: a JSON file or a preset (" + presets +
                               "); none: raw field for emission/mip, viridis for dvr");
  o->o_tf_range =
      cmd.add_option("--tf-range", o->tf_range,
                     "transfer function value range MIN,MAX (default: the field range for presets, "
                     "the file's own range for files, whose control points it stretches)");
  o->o_tf_scale = cmd.add_option("--tf-scale", o->tf_scale,
                                 "linear or log (default: the file's, linear for presets)");
  o->o_tf_opacity = cmd.add_option("--tf-opacity", o->tf_opacity,
                                   "preset opacity at the top of the range, per reference length")
                        ->capture_default_str();
  o->o_field = cmd.add_option("--field", o->field, "field to render (default: the first)");
  o->o_max_level = cmd.add_option("--max-level", o->max_level, "finest level used (default: all)");
  o->o_lod = cmd.add_option(
      "--lod", o->lod_pixels,
      "level of detail: each region at the coarsest level whose cells project to at most "
      "PIXELS pixels (0: every level, exact)");
  o->o_spc = cmd.add_option("--samples-per-cell", o->samples_per_cell,
                            "slice planes per cell of each level")
                 ->capture_default_str();
  o->o_ref =
      cmd.add_option("--reference-length", o->reference_length,
                     "path length TF opacities refer to, world units (default: a level-0 cell)");
  o->o_background = cmd.add_option("--background", o->background, "PNG background R,G,B in [0,1]")
                        ->default_str("0,0,0");
  o->renderer = defaults.renderer;
  o->o_renderer =
      cmd.add_option("--renderer", o->renderer_name,
                     "vulkan (the slicer) or cpu (the exact reference); default vulkan when a "
                     "Vulkan device exists, else cpu with a warning")
          ->default_str(render::to_string(default_renderer()));
  o->o_target =
      cmd.add_option("--target", o->target, "Vulkan render target: rgba16f, rgba8 or rgba32f")
          ->default_str(render::to_string(defaults.renderer.target));
  o->o_device = cmd.add_option("--device", o->renderer.device,
                               "Vulkan device: index or name substring (default: the best one)");
  o->o_volume_precision =
      cmd.add_option("--volume-precision", o->volume_precision, "Vulkan grid images: float or half")
          ->default_str(render::to_string(defaults.renderer.volume_precision));
  o->o_budget = cmd.add_option("--gpu-memory-budget", o->renderer.gpu_memory_budget_mib,
                               "Vulkan grid image budget, MiB")
                    ->capture_default_str();
  o->o_gpu_timeout =
      cmd.add_option("--gpu-timeout", o->renderer.gpu_timeout_s,
                     "seconds one GPU submission may run before the frame ends with an error, "
                     "once the device is idle (0: no limit)")
          ->capture_default_str();
  o->o_threads =
      cmd.add_option("--threads", o->renderer.threads, "CPU renderer threads (0: all cores)")
          ->capture_default_str();
  o->o_cpu_integration = cmd.add_option("--cpu-integration", o->cpu_integration,
                                        "exact (cell segments) or slice (the GPU slicer's samples)")
                             ->default_str(render::to_string(defaults.renderer.cpu_integration));
  o->o_linear_steps = cmd.add_option("--linear-steps", o->renderer.linear_steps,
                                     "exact + linear: sub-steps per cell")
                          ->capture_default_str();
  o->o_float16_remedy =
      cmd.add_option(
             "--float16-remedy", o->float16_remedy,
             "auto: an rgba16f dvr frame predicted to stagnate (float16 accumulation off by "
             "more than 2e-3), and every emission frame, is drawn into rgba32f, said by "
             "--stats; off: never")
          ->default_str(render::to_string(defaults.renderer.float16_remedy));
  o->o_segments =
      cmd.add_option("--segments", o->segments,
                     "Vulkan: what a slice fragment integrates: exact (its own ray segment, "
                     "sampled at the segment's midpoint), classic (the plane spacing, sampled at "
                     "the plane) or cells (its segment cell by cell, nearest sampling: the exact "
                     "integral)")
          ->default_str(render::to_string(defaults.renderer.segments));
  return o;
}

render::Scene scene_from_command_line(const FrameOptions& o,
                                      std::optional<render::RendererKind> renderer_default) {
  render::Scene s;
  if (!o.scene.empty()) {
    s = render::read_scene(o.scene);
  } else {
    s.renderer.name = renderer_default.value_or(default_renderer());
  }
  if (given(o.o_dataset)) s.dataset = o.dataset;
  if (s.dataset.empty())
    throw DataError(
        "give a DATASET (a plotfile directory, a Chombo or FLASH file, or preset:NAME[:SEED]) "
        "or --scene FILE.json");
  s.dataset = dataset_spec(s.dataset, o.format); // --format applies to a scene's data set too

  if (given(o.o_step) && given(o.o_time))
    throw DataError("--step and --time both pick a step: give one of them");
  if (given(o.o_step)) s.step = o.step;
  if (given(o.o_time))
    s.step = io::names_series(s.dataset) ? io::open_series(s.dataset).nearest_step(o.time) : 0;

  render::FrameDescription& f = s.frame;
  if (given(o.o_size)) parse_size(o.size, "--size", f.width, f.height);
  if (given(o.o_mode)) f.mode = render::parse_render_mode(o.mode);
  if (given(o.o_sampling)) f.sampling = render::parse_sampling(o.sampling);
  if (given(o.o_field)) f.field = o.field;
  if (given(o.o_max_level)) f.max_level = o.max_level;
  if (given(o.o_lod)) f.lod_pixels = render::check_lod_pixels(o.lod_pixels, "--lod");
  if (given(o.o_spc)) f.samples_per_cell = o.samples_per_cell;
  if (given(o.o_ref)) f.reference_length = o.reference_length;
  if (given(o.o_background)) f.background = parse_vec3(o.background, "--background");
  if (given(o.o_grid_overlay)) s.grid_overlay = o.grid_overlay;
  apply_camera(o, s);
  apply_tf(o, s);
  apply_renderer(o, s.renderer);

  if (!o.save_scene.empty()) {
    // Paths given relative to the working directory would mean something else next to the scene
    // file: the saved scene names them absolutely.
    render::Scene saved = s;
    saved.dataset = io::absolute_dataset(saved.dataset);
    if (saved.tf && !saved.tf->file.empty()) saved.tf->file = absolute_path(saved.tf->file);
    render::write_scene(o.save_scene, saved);
  }
  return s;
}

OutputOptions output_options(const FrameOptions& o) {
  return o.output;
}

void require_image_output(const OutputOptions& out) {
  if (out.out.empty() && out.raw.empty())
    throw DataError("give --out IMG.png and/or --raw IMG.npy");
}

void write_image_outputs(const OutputOptions& out, const render::Image& image, bool has_tf,
                         const render::Vec3& background) {
  if (!out.raw.empty())
    io::write_npy(
        out.raw, render::to_float32(image),
        {static_cast<std::size_t>(image.height), static_cast<std::size_t>(image.width), 4});
  if (!out.out.empty())
    io::write_png(out.out, image.width, image.height,
                  render::to_display_rgba8(image, !has_tf, background));
}

void add_grid_overlay_option(CLI::App& cmd, FrameOptions& o) {
  o.o_grid_overlay = cmd.add_flag(
      "--grid-overlay", o.grid_overlay,
      "draw the AMR grid boxes over the image, coloured by level (scene effect \"grid_overlay\")");
}

void add_budget_options(CLI::App& cmd, FrameOptions& o) {
  cmd.add_option(
         "--budget-ms", o.output.budget_ms,
         "frame-time budget: use the most accurate setting of the measured front that fits it "
         "(renderer, samples per cell, target, sampling, max level, volume precision)")
      ->check(CLI::NonNegativeNumber);
  cmd.add_option("--accuracy-front", o.output.accuracy_front,
                 "the front for --budget-ms: accuracy.csv of `amrvr bench accuracy`")
      ->capture_default_str();
}

bool renderer_given(const FrameOptions& o) {
  return given(o.o_renderer) || given(o.o_device);
}

} // namespace amrvr::app

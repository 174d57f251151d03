// amrvr view [DATASET] [frame options]: the interactive viewer (issue 5). A GLFW window shows
// frames of the same offscreen renderer `render` uses (vk::SliceRenderer, or the CPU renderer);
// the window only presents (vk::Window). Interactivity comes from the paper's §5 multiresolution:
// a coarser transient level at a reduced resolution while the camera moves, then the still level
// at full resolution once it rests (view::Refinement). Data streams in: the window opens on the
// structure and the finest fully loaded level is drawn while a background thread reads finer ones
// (view::ProgressiveLoader). `--budget-ms` picks the moving setting from the measured accuracy
// front (view/transient_budget.hpp). Every frame is made by Viewer::render_frame. Scripted runs
// (--camera-path, --frames, --input-script, --screenshot, --frame-times) end by themselves, for
// tests and benchmarks; the scripted input goes through the same handlers as real GLFW events.
// What each key does, the title's text and the rules of the viewer's options are engine/view's
// (key_map, window_title, viewer_options); this file wires them to GLFW and runs them.
#include "commands.hpp"

#ifdef AMRVR_WITH_VULKAN
#include "cluster_cli.hpp"
#include "frame_options.hpp"

#include "cluster/remote_frame_source.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/image.hpp"
#include "io/series.hpp"
#include "render/budget.hpp"
#include "render/cpu_renderer.hpp"
#include "render/grid_overlay.hpp"
#include "render/level_of_detail.hpp"
#include "render/scene.hpp"
#include "spatial/kd_tree_cache.hpp"
#include "view/camera_controller.hpp"
#include "view/camera_path.hpp"
#include "view/frame_source.hpp"
#include "view/input_script.hpp"
#include "view/key_map.hpp"
#include "view/progressive_loader.hpp"
#include "view/refinement.hpp"
#include "view/tf_state.hpp"
#include "view/transient_budget.hpp"
#include "view/viewer_options.hpp"
#include "view/window_title.hpp"
#include "vk/context.hpp"
#include "vk/renderer_settings.hpp"
#include "vk/slice_renderer.hpp"
#include "vk/slicer_frame_source.hpp"
#include "vk/window.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <thread>
#endif

#include <memory>
#include <string>

namespace amrvr::app {

#ifdef AMRVR_WITH_VULKAN
namespace {

// The key map (view/key_map.hpp) holds GLFW's codes as plain numbers; here, where GLFW's header
// is included, each is checked against GLFW's own constant.
static_assert(view::keys::kSpace == GLFW_KEY_SPACE && view::keys::kMinus == GLFW_KEY_MINUS &&
              view::keys::kEqual == GLFW_KEY_EQUAL &&
              view::keys::kLeftBracket == GLFW_KEY_LEFT_BRACKET &&
              view::keys::kRightBracket == GLFW_KEY_RIGHT_BRACKET);
static_assert(view::keys::kEscape == GLFW_KEY_ESCAPE && view::keys::kTab == GLFW_KEY_TAB &&
              view::keys::kRight == GLFW_KEY_RIGHT && view::keys::kLeft == GLFW_KEY_LEFT &&
              view::keys::kDown == GLFW_KEY_DOWN && view::keys::kUp == GLFW_KEY_UP &&
              view::keys::kPageUp == GLFW_KEY_PAGE_UP &&
              view::keys::kPageDown == GLFW_KEY_PAGE_DOWN);
static_assert(view::keys::kKeypadSubtract == GLFW_KEY_KP_SUBTRACT &&
              view::keys::kKeypadAdd == GLFW_KEY_KP_ADD);
static_assert(view::keys::letter('a') == GLFW_KEY_A && view::keys::letter('z') == GLFW_KEY_Z &&
              view::keys::digit('0') == GLFW_KEY_0 && view::keys::digit('9') == GLFW_KEY_9);
static_assert(view::keys::kModShift == GLFW_MOD_SHIFT &&
              view::keys::kMouseLeft == GLFW_MOUSE_BUTTON_LEFT &&
              view::keys::kMouseRight == GLFW_MOUSE_BUTTON_RIGHT &&
              view::keys::kMouseMiddle == GLFW_MOUSE_BUTTON_MIDDLE);

// The viewer's own options (engine/view/viewer_options.hpp) and the options it shares with other
// commands.
struct ViewOptions : view::ViewerOptions {
  std::shared_ptr<FrameOptions> frame;
  CurveCli curve;
};

void print_keys() {
  std::fputs(view::key_help().c_str(), stdout);
  std::fflush(stdout);
}

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The targets the T key cycles through, in order.
constexpr render::TargetFormat kTargets[] = {
    render::TargetFormat::Rgba16f, render::TargetFormat::Rgba8, render::TargetFormat::Rgba32f};

class Viewer {
public:
  // The viewer's state from the options (the data set's structure, the frame, the camera, the
  // refinement); no thread, window or device yet, so --print-scene ends before any comes up.
  Viewer(const ViewOptions& o, render::Scene scene)
      : o_(o), scene_(std::move(scene)), h_(io::open_step(scene_.dataset, scene_.step)),
        trees_(h_) {
    if (h_.num_levels() == 0 || h_.fields.empty())
      throw DataError(h_.name + ": no levels or no fields");
    if (!o.camera_path.empty()) path_ = view::CameraPath::read(o.camera_path);
    if (!o.input_script.empty()) script_ = view::read_input_script(o.input_script);
    const OutputOptions out = output_options(*o.frame);
    budget_ms_ = out.budget_ms; // >= 0: add_budget_options checks it
    if (budget_ms_ > 0.0) {
      front_file_ = out.accuracy_front;
      front_ = render::read_accuracy_front(
          front_file_); // a missing file is named before any window opens
    }
    scripted_ = path_.has_value() || !script_.empty() || o.frames > 0;
    // Frame numbers to drive: at least the path's and the script's, then refine and end.
    frames_ = std::max(o.frames, path_ ? path_->last_frame() + 1 : 0);
    if (!script_.empty()) frames_ = std::max(frames_, script_.back().frame + 1);

    // The frame the options describe, with its TF built once (resolving may scan the data).
    base_ = render::frame_of(scene_, h_);
    const render::ResolvedFrame rf = render::resolve(base_, h_);
    base_.tf = rf.desc.tf;
    base_.field = rf.desc.field;
    base_.reference_length = rf.desc.reference_length;
    component_ = rf.component;
    home_ = *rf.desc.camera;
    // The field's range only where presets need it (scanning may read the data).
    tf_.emplace(base_.tf, scene_.tf,
                base_.tf ? amr::FieldRange{}
                         : render::field_range(h_, component_, base_.max_level));
    mode_ = base_.mode;
    sampling_ = base_.sampling;
    target_ = 0;
    for (int i = 0; i < 3; ++i)
      if (scene_.renderer.target == kTargets[i]) target_ = i;
    grid_ = o.grid;

    controller_ = std::make_unique<view::CameraController>(home_, h_.prob_lo, h_.prob_hi);
    refinement_ = std::make_unique<view::Refinement>(view::refinement_settings(o, base_.max_level),
                                                     h_.finest_level());
  }

  // The frame source, the device and the window.
  void open() {
    const ViewOptions& o = o_;
    // Streamed loading: from here on every reader of cell data (both renderers) goes through the
    // loader's store; it starts now, so the data arrives while the window and device come up.
    if (o.remote.empty()) {
      loader_ = std::make_unique<view::ProgressiveLoader>(
          h_, view::LoaderOptions{component_, std::chrono::milliseconds(o.load_delay_ms)});
      h_.set_source(loader_->source());
      loader_->start();
      refinement_->set_available_level(-1);
    } else {
      // Remote: the cluster holds the cell data; here only the structure (domain, levels) is used.
      cluster::RemoteClientOptions ro;
      ro.jpeg_quality = o.jpeg_quality;
      ro.timeout = std::chrono::milliseconds(static_cast<long long>(o.remote_timeout_s * 1000.0));
      cluster::TransportOptions t;
      apply_node_curve(o.curve, t);
      if (!t.curve && !cluster::is_loopback(o.remote))
        throw DataError("--remote " + o.remote +
                        ": not a loopback endpoint; other interfaces need CURVE (--curve-key and "
                        "--server-key)");
      ro.curve = t.curve;
      // The window stays responsive while the cluster renders; its input waits in the queue until
      // the frame is shown, except a request to quit.
      auto remote = std::make_unique<cluster::RemoteFrameSource>(o.remote, ro, [this] {
        glfwPollEvents();
        if (glfwWindowShouldClose(window_->handle()) || quit_queued())
          throw std::runtime_error("view: closed while waiting for a remote frame");
      });
      remote_ = remote.get();
      source_ = std::move(remote);
      refinement_->set_available_level(h_.finest_level());
    }

    vk::ContextOptions co = vk::context_options(scene_.renderer);
    co.validation = o.validation;
    co.instance_extensions = vk::Window::required_instance_extensions();
    co.swapchain = true;
    ctx_ = std::make_unique<vk::Context>(co);
    log_ = ctx_->validation_log();
    window_ = std::make_unique<vk::Window>(
        *ctx_, vk::WindowOptions{base_.width, base_.height, "amrvr view: " + h_.name, !o.no_vsync});
    make_local_source();
    GLFWwindow* w = window_->handle();
    glfwSetWindowUserPointer(w, this);
    // GLFW's callbacks only queue what happened (handle_window_events runs it between frames):
    // a handler may throw, which must not unwind through GLFW's C frames, and a key pressed while
    // a remote frame is awaited must not change the frame being made.
    glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int, int action, int mods) {
      if (action != GLFW_RELEASE) self(win)->queue({WindowEvent::Key, key, mods});
    });
    glfwSetMouseButtonCallback(w, [](GLFWwindow* win, int button, int action, int mods) {
      self(win)->queue({WindowEvent::Button, button, mods, action == GLFW_PRESS ? 1.0 : 0.0});
    });
    glfwSetCursorPosCallback(w, [](GLFWwindow* win, double x, double y) {
      self(win)->queue({WindowEvent::Cursor, 0, 0, x, y});
    });
    glfwSetScrollCallback(w, [](GLFWwindow* win, double, double dy) {
      self(win)->queue({WindowEvent::Scroll, 0, 0, dy});
    });
    glfwSetFramebufferSizeCallback(
        w, [](GLFWwindow* win, int, int) { self(win)->queue({WindowEvent::Resize}); });
    apply_budget();
  }

  ~Viewer() {
    if (loader_) loader_->stop();
    source_.reset();
    window_.reset();
  }

  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  // Runs until the window closes (or the script ends); returns the validation message count.
  void run() {
    if (!o_.hidden_help) print_keys();
    // Closed however run() ends, an exception included.
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> times(nullptr, &std::fclose);
    if (!o_.frame_times.empty()) {
      times.reset(std::fopen(o_.frame_times.c_str(), "w"));
      if (times == nullptr) throw DataError(o_.frame_times + ": cannot write the frame-time file");
      std::fprintf(times.get(),
                   "frame,t_s,seconds,stage,level,scale,width,height,patches,loaded_level\n");
    }
    const double t_start = now_seconds();
    std::size_t next_event = 0;
    int presented = 0;
    int driven = 0;      // script/path frame numbers delivered so far
    bool settled = true; // the last delivered frame number has been drawn (or needed nothing)
    std::vector<std::uint8_t> last_rgba;
    int last_w = 0, last_h = 0;
    GLFWwindow* w = window_->handle();
    while (!glfwWindowShouldClose(w)) {
      const bool loading = poll_loader();
      // Scripted runs: frame number k's events and camera are delivered once frame k-1 is drawn.
      if (scripted_ && settled && driven < frames_) {
        for (; next_event < script_.size() && script_[next_event].frame <= driven; ++next_event)
          deliver(script_[next_event]);
        if (path_ && driven <= path_->last_frame()) {
          controller_->set_camera(path_->at(driven));
          refinement_->changed(now_seconds(), true);
        }
        ++driven;
        settled = false;
      }
      glfwPollEvents();
      handle_window_events();
      if (glfwWindowShouldClose(w)) break;
      int fw = 0, fh = 0;
      window_->framebuffer_size(fw, fh);
      const double now = now_seconds();
      const auto req = fw > 0 && fh > 0 ? refinement_->next(now) : std::nullopt; // minimized: skip
      if (!req) {
        // Nothing due: the frame number is done, unless nothing could be drawn yet (level 0 still
        // loading), so a script's frames are frames that were seen.
        settled = refinement_->available_level() >= 0;
        if (scripted_ && driven >= frames_ && next_event >= script_.size() &&
            refinement_->at_full_quality()) {
          if (!o_.screenshot.empty()) capture(last_rgba, last_w, last_h);
          break;
        }
        double wait = refinement_->wait_seconds(now);
        if (loading)
          wait =
              wait >= 0 ? std::min(wait, 0.05) : 0.05; // look for new levels, update the progress
        if (scripted_)
          std::this_thread::sleep_for(
              std::chrono::duration<double>(wait > 0 ? std::min(wait, 0.05) : 0.01));
        else
          glfwWaitEventsTimeout(wait > 0 ? wait : 0.5);
        handle_window_events();
        continue;
      }
      const double t0 = now_seconds();
      render::ResolvedFrame rf;
      const render::Image image = render_frame(*req, fw, fh, &rf);
      auto rgba = display_of(image, rf);
      if (!window_->present(rgba.data(), image.width, image.height)) continue;
      const double dt = now_seconds() - t0;
      refinement_->rendered(*req);
      ++presented;
      settled = true;
      last_rgba = std::move(rgba);
      last_w = image.width;
      last_h = image.height;
      update_title(dt, *req, fw, fh);
      if (times != nullptr)
        std::fprintf(
            times.get(), "%d,%.4f,%.4f,%s,%d,%.3f,%d,%d,%d,%d\n", presented - 1, t0 - t_start, dt,
            req->full_quality ? "full" : (req->scale < 1.0 ? "moving" : "refine"), req->max_level,
            req->scale, image.width, image.height, last_patches_, refinement_->available_level());
    }
    if (remote_) std::printf("remote: %s\n", remote_->summary().c_str());
    // Closing mid-load: the loader stops between grids and is joined before the window goes.
    const view::LoadProgress p = loader_ ? loader_->progress() : view::LoadProgress{};
    if (loader_) loader_->stop();
    if (loader_ && !p.done && p.error.empty())
      std::printf("loading: stopped at %s (%s of 0..%d complete, %lld of %lld grids)\n",
                  p.describe().c_str(),
                  p.usable_level() < 0 ? "no level"
                                       : ("levels 0.." + std::to_string(p.usable_level())).c_str(),
                  h_.finest_level(), static_cast<long long>(p.grids_loaded),
                  static_cast<long long>(p.grids_total));
    std::printf("view: %d frames presented, %d swapchain builds\n", presented,
                window_->swapchain_builds());
  }

  [[nodiscard]] std::shared_ptr<const vk::ValidationLog> validation_log() const { return log_; }
  void close_gpu() {
    source_.reset();
    window_.reset();
    ctx_.reset();
  }

  // The view as a scene file (`C`, --print-scene): the scene every frame of the still level hands
  // the frame source, at the window's size (the frame's before the window opens).
  void print_scene() {
    int fw = base_.width, fh = base_.height;
    if (window_) window_->framebuffer_size(fw, fh);
    const render::Scene s = scene_of(current_frame(refinement_->still_level(), fw, fh));
    std::printf("%s\n", render::scene_to_json(s).c_str());
    std::fflush(stdout);
  }

private:
  static Viewer* self(GLFWwindow* w) { return static_cast<Viewer*>(glfwGetWindowUserPointer(w)); }

  // One input from GLFW, as its callback saw it; a = key or button, b = mods, x/y the cursor
  // position, x the scroll offset or 1 for a button press.
  struct WindowEvent {
    enum Kind { Key, Button, Cursor, Scroll, Resize } kind;
    int a = 0, b = 0;
    double x = 0, y = 0;
  };

  // Called from GLFW's C frames: nothing may escape.
  void queue(const WindowEvent& e) noexcept {
    try {
      window_events_.push_back(e);
    } catch (...) { // out of memory: this input is lost, the viewer goes on
    }
  }

  [[nodiscard]] bool quit_queued() const {
    return std::any_of(window_events_.begin(), window_events_.end(), [](const WindowEvent& e) {
      return e.kind == WindowEvent::Key && view::key_action(e.a, e.b) == view::ViewerAction::Quit;
    });
  }

  // The queued input, in order, by the same handlers the input script uses.
  void handle_window_events() {
    std::vector<WindowEvent> events;
    events.swap(window_events_);
    for (const WindowEvent& e : events) {
      switch (e.kind) {
      case WindowEvent::Key:
        on_key(e.a, e.b);
        break;
      case WindowEvent::Button:
        on_mouse_button(e.a, e.x != 0.0, e.b);
        break;
      case WindowEvent::Cursor:
        on_cursor(e.x, e.y);
        break;
      case WindowEvent::Scroll:
        on_scroll(e.x);
        break;
      case WindowEvent::Resize:
        on_resize();
        break;
      }
    }
  }

  // Presents the last full-quality frame once more and reads it back from the swapchain image, so
  // the screenshot is what the window showed, through the whole present path.
  void capture(const std::vector<std::uint8_t>& rgba, int w, int h) {
    if (rgba.empty())
      throw std::runtime_error("--screenshot: no frame was presented (window minimized?)");
    bool done = false;
    for (int attempt = 0; attempt < 10 && !done; ++attempt) {
      done = window_->present(rgba.data(), w, h, true);
      if (!done) glfwWaitEventsTimeout(0.05);
    }
    if (!done) throw std::runtime_error("--screenshot: the window could not present (minimized?)");
    io::write_png(o_.screenshot, window_->captured_width(), window_->captured_height(),
                  window_->captured());
    std::printf("screenshot: %s (%dx%d, as presented)\n", o_.screenshot.c_str(),
                window_->captured_width(), window_->captured_height());
  }

  // The frame source when the data is here: the slicer (its target cycled by the F key) or the
  // exact CPU renderer, with the scene's settings.
  void make_local_source() {
    if (remote_) return;
    source_.reset();
    const render::RendererSettings r = renderer_settings();
    if (r.name == render::RendererKind::Cpu) {
      source_ = std::make_unique<view::CpuFrameSource>(h_, render::cpu_options(r));
      return;
    }
    ctx_->wait_idle();
    source_ = std::make_unique<vk::SlicerFrameSource>(*ctx_, h_, vk::slicer_options(r));
  }

  // The scene's renderer settings with the target the F key chose: what the local source is made
  // with and what every frame's scene says (`C`, --print-scene, --remote).
  [[nodiscard]] render::RendererSettings renderer_settings() const {
    render::RendererSettings r = scene_.renderer;
    r.target = kTargets[target_];
    return r;
  }

  [[nodiscard]] bool on_slicer() const { return source_ && source_->name() == "vulkan"; }

  // The frame as it is now, at `w`×`h` pixels with the levels of `req`.
  render::FrameDescription current_frame(int max_level, int w, int h) const {
    render::FrameDescription f = base_;
    f.camera = controller_->camera();
    f.width = std::max(1, w);
    f.height = std::max(1, h);
    f.max_level = max_level;
    f.mode = mode_;
    f.sampling = sampling_;
    f.tf = tf_->tf();
    return f;
  }

  // The one place a frame is made (the window loop and `S` both come here): the view as it is now
  // at the request's level and a `req.scale` fraction of `fw`×`fh`. A remote frame source would
  // replace the body. Levels are at most the loaded ones (the refinement caps its requests).
  render::Image render_frame(const view::RenderRequest& req, int fw, int fh,
                             render::ResolvedFrame* out_rf) {
    const int w = std::max(1, static_cast<int>(std::lround(fw * req.scale)));
    const int h = std::max(1, static_cast<int>(std::lround(fh * req.scale)));
    render::FrameDescription f = current_frame(req.max_level, w, h);
    if (budget_ && !req.full_quality) { // moving frames: the budget's setting
      if (budget_->point.renderer == "vulkan")
        f.samples_per_cell = budget_->point.samples_per_cell; // CPU rows: n/a
      f.sampling = render::parse_sampling(budget_->point.sampling);
    }
    if (!req.full_quality && o_.moving_lod > 0.0) f.lod_pixels = o_.moving_lod;
    if (f.mode == render::RenderMode::Dvr && !f.tf) f.tf = tf_->dvr_tf();
    const render::ResolvedFrame rf = render::resolve(f, h_);
    *out_rf = rf;
    // Level of detail depends on the camera: that tree is built for this frame; the full
    // hierarchy's trees per level are cached.
    const auto tree = [&]() -> const spatial::KdTree& {
      if (rf.desc.lod_pixels > 0.0) return lod_tree_.emplace(render::frame_tree(h_, rf));
      return trees_.tree(rf.max_level);
    };
    const render::Scene scene = scene_of(f);
    view::SourceFrame frame = source_->render({rf, tree, scene, !req.full_quality});
    last_patches_ = frame.patches;
    last_resident_ = frame.resident_bytes;
    display_ = std::move(frame.display);
    if (grid_ && !display_) render::draw_grid_overlay(frame.image, h_, rf);
    return std::move(frame.image);
  }

  // The view as a scene (`C` prints it, --remote sends it): this frame, the TF named by its
  // preset spec (or the scene's own), not stored as a table.
  render::Scene scene_of(const render::FrameDescription& f) const {
    render::Scene s = scene_;
    s.frame = f;
    s.frame.tf.reset();
    s.camera_from_data = {};
    s.renderer = renderer_settings();
    if (auto spec = tf_->spec()) s.tf = std::move(spec);
    return s;
  }

  // What the window shows for a frame of render_frame.
  std::vector<std::uint8_t> display_of(const render::Image& image,
                                       const render::ResolvedFrame& rf) {
    if (display_) {
      std::vector<std::uint8_t> d = std::move(*display_);
      display_.reset();
      return d;
    }
    return render::to_display_rgba8(image, !rf.desc.tf.has_value(), rf.desc.background);
  }

  // New levels from the loader: the refinement may draw them; progress goes to stdout per level and
  // to the title while nothing is drawn. Returns whether loading goes on. A read error ends the
  // viewer with that message.
  bool poll_loader() {
    if (!loader_) return false; // --remote: the data stays on the cluster
    const view::LoadProgress p = loader_->progress();
    if (!p.error.empty()) throw DataError(h_.name + ": " + p.error);
    const int usable = p.usable_level();
    if (usable != refinement_->available_level()) {
      refinement_->set_available_level(usable);
      if (p.done)
        std::printf("loading: all %d levels loaded (%lld grids, %.1f MiB) in %.2f s\n",
                    p.num_levels, static_cast<long long>(p.grids_total),
                    static_cast<double>(p.bytes_loaded) / 1048576.0, p.seconds);
      else
        std::printf(
            "loading: level %d of 0..%d ready (%lld of %lld grids, %.0f %% of the cells, %.2f s)\n",
            usable, h_.finest_level(), static_cast<long long>(p.grids_loaded),
            static_cast<long long>(p.grids_total), p.fraction() * 100.0, p.seconds);
      std::fflush(stdout);
    }
    const std::string text = p.done ? std::string() : p.describe();
    if (text != loading_text_ && (text.empty() || now_seconds() - last_title_ > 0.1)) {
      loading_text_ = text;
      set_title();
      last_title_ = now_seconds();
    }
    return !p.done;
  }

  // The last frame's line (or "structure only" before the first), then the loading progress.
  void set_title() {
    glfwSetWindowTitle(window_->handle(),
                       view::window_title(h_.name, title_frame_, loading_text_).c_str());
  }

  // --budget-ms: the moving setting for the current window size and still level.
  void apply_budget() {
    if (budget_ms_ <= 0.0) return;
    int fw = 0, fh = 0;
    window_->framebuffer_size(fw, fh);
    if (fw <= 0 || fh <= 0) return; // minimized: keep the last choice
    view::TransientRequest r;
    r.renderer = on_slicer() ? "vulkan" : "cpu";
    r.device = on_slicer() ? ctx_->device().name : "cpu";
    r.width = fw;
    r.height = fh;
    r.still_level = refinement_->still_level();
    r.budget_ms = budget_ms_;
    r.preferred_scale = o_.moving_scale;
    const auto c = view::choose_transient(front_, r);
    if (!c)
      throw DataError(front_file_ + ": no measured point for the " + r.renderer + " renderer on '" +
                      r.device + "' at or below level " + std::to_string(r.still_level) +
                      " (run `amrvr bench accuracy` on it)");
    refinement_->set_transient(c->point.max_level, c->scale);
    const std::string text = view::describe(*c, budget_ms_);
    if (text != budget_text_) {
      std::printf("%s\n", text.c_str());
      std::fflush(stdout);
      budget_text_ = text;
    }
    budget_ = *c;
  }

  void update_title(double dt, const view::RenderRequest& req, int fw, int fh) {
    title_frame_ = view::TitleFrame{.seconds = dt,
                                    .level = req.max_level,
                                    .finest_level = h_.finest_level(),
                                    .full_quality = req.full_quality,
                                    .scale = req.scale,
                                    .window_width = fw,
                                    .window_height = fh,
                                    .patches = last_patches_,
                                    .resident_bytes = last_resident_,
                                    .mode = mode_,
                                    .sampling = sampling_,
                                    .source_status = source_->status()};
    set_title();
  }

  void settings_changed() { refinement_->changed(now_seconds(), false); }
  void camera_moved() { refinement_->changed(now_seconds(), true); }

  void print_levels() const {
    std::printf("levels: still %d, transient %d\n", refinement_->still_level(),
                refinement_->transient_level());
  }

  void change_still_level(int step) {
    refinement_->set_still_level(refinement_->still_level() + step);
    apply_budget();
    print_levels();
    settings_changed();
  }

  void snap_to_axis(int axis, bool negative) {
    controller_->snap_to_axis(axis, negative);
    settings_changed();
  }

  void fly(double right, double up, double forward) {
    controller_->fly(right, up, forward);
    camera_moved();
  }

  void cycle_preset(int step) {
    tf_->cycle_preset(step);
    std::printf("%s\n", tf_->describe().c_str());
    settings_changed();
  }

  void scale_opacity(double factor) {
    if (!tf_->scale_opacity(factor)) {
      std::printf("opacity scaling works on presets: press t to pick one\n");
      return;
    }
    std::printf("%s\n", tf_->describe().c_str());
    settings_changed();
  }

  // What a key does is the key map's (view/key_map.hpp); how is here.
  void on_key(int key, int mods) {
    using view::ViewerAction;
    const double step = 0.02; // fly: 2% of the domain diagonal per key event
    switch (view::key_action(key, mods)) {
    case ViewerAction::FlyForward:
      fly(0, 0, step);
      return;
    case ViewerAction::FlyBack:
      fly(0, 0, -step);
      return;
    case ViewerAction::FlyLeft:
      fly(-step, 0, 0);
      return;
    case ViewerAction::FlyRight:
      fly(step, 0, 0);
      return;
    case ViewerAction::FlyUp:
      fly(0, step, 0);
      return;
    case ViewerAction::FlyDown:
      fly(0, -step, 0);
      return;
    case ViewerAction::ResetView:
      controller_->reset();
      settings_changed();
      return;
    case ViewerAction::LookAlongMinusX:
      snap_to_axis(0, false);
      return;
    case ViewerAction::LookAlongPlusX:
      snap_to_axis(0, true);
      return;
    case ViewerAction::LookAlongMinusY:
      snap_to_axis(1, false);
      return;
    case ViewerAction::LookAlongPlusY:
      snap_to_axis(1, true);
      return;
    case ViewerAction::LookAlongMinusZ:
      snap_to_axis(2, false);
      return;
    case ViewerAction::LookAlongPlusZ:
      snap_to_axis(2, true);
      return;
    case ViewerAction::StillLevelUp:
      change_still_level(1);
      return;
    case ViewerAction::StillLevelDown:
      change_still_level(-1);
      return;
    case ViewerAction::NextTfPreset:
      cycle_preset(1);
      return;
    case ViewerAction::PreviousTfPreset:
      cycle_preset(-1);
      return;
    case ViewerAction::OpacityUp:
      scale_opacity(1.25);
      return;
    case ViewerAction::OpacityDown:
      scale_opacity(1.0 / 1.25);
      return;
    case ViewerAction::CycleMode:
      mode_ = mode_ == render::RenderMode::Dvr        ? render::RenderMode::Emission
              : mode_ == render::RenderMode::Emission ? render::RenderMode::Mip
                                                      : render::RenderMode::Dvr;
      std::printf("mode: %s\n", render::to_string(mode_));
      settings_changed();
      return;
    case ViewerAction::CycleTarget:
      if (!on_slicer()) {
        std::printf(
            "target formats are a Vulkan renderer setting (this view uses the %s renderer)\n",
            source_->name().c_str());
        return;
      }
      target_ = (target_ + 1) % 3;
      make_local_source();
      std::printf("target: %s\n", render::to_string(kTargets[target_]));
      settings_changed();
      return;
    case ViewerAction::ToggleSampling:
      sampling_ = sampling_ == render::Sampling::Nearest ? render::Sampling::Linear
                                                         : render::Sampling::Nearest;
      std::printf("sampling: %s\n", render::to_string(sampling_));
      settings_changed();
      return;
    case ViewerAction::ToggleGridOverlay:
      grid_ = !grid_;
      settings_changed();
      return;
    case ViewerAction::ToggleVsync:
      window_->set_vsync(!window_->vsync());
      std::printf("vsync: %s\n", window_->vsync() ? "on" : "off");
      settings_changed();
      return;
    case ViewerAction::SavePng:
      save_png();
      return;
    case ViewerAction::PrintScene:
      print_scene();
      return;
    case ViewerAction::PrintKeys:
      print_keys();
      return;
    case ViewerAction::Quit:
      glfwSetWindowShouldClose(window_->handle(), GLFW_TRUE);
      return;
    case ViewerAction::None:
    case ViewerAction::Orbit: // mouse actions: no key has them
    case ViewerAction::Pan:
    case ViewerAction::Zoom:
      return;
    }
  }

  void on_mouse_button(int button, bool press, int mods) {
    if (!press) {
      drag_ = Drag::None;
      return;
    }
    switch (view::button_action(button, mods)) {
    case view::ViewerAction::Orbit:
      drag_ = Drag::Orbit;
      return;
    case view::ViewerAction::Pan:
      drag_ = Drag::Pan;
      return;
    case view::ViewerAction::Zoom:
      drag_ = Drag::Zoom;
      return;
    default: // other buttons leave the drag as it is
      return;
    }
  }

  void on_cursor(double x, double y) {
    const double dx = x - cursor_x_, dy = y - cursor_y_;
    cursor_x_ = x;
    cursor_y_ = y;
    if (drag_ == Drag::None) return;
    int ww = 0, wh = 0; // screen coordinates, like the cursor (not framebuffer pixels)
    glfwGetWindowSize(window_->handle(), &ww, &wh);
    if (drag_ == Drag::Orbit)
      controller_->orbit(dx, dy, wh);
    else if (drag_ == Drag::Pan)
      controller_->pan(dx, dy, ww, wh);
    else
      controller_->zoom(-dy / 20.0);
    camera_moved();
  }

  void on_scroll(double dy) {
    if (view::wheel_action() != view::ViewerAction::Zoom) return;
    controller_->zoom(dy);
    camera_moved();
  }

  void on_resize() {
    apply_budget();
    settings_changed();
  }

  // Scripted events go through the same handlers as GLFW's callbacks.
  void deliver(const view::InputEvent& e) {
    switch (e.kind) {
    case view::InputKind::Key: {
      const std::optional<int> key = view::script_key_code(e.key);
      if (!key) throw DataError("input script: no key '" + e.key + "'");
      on_key(*key, e.shift ? view::keys::kModShift : 0);
      break;
    }
    case view::InputKind::Drag: {
      const int button = view::script_button_code(e.button);
      on_cursor(e.x0, e.y0);
      on_mouse_button(button, true, 0);
      for (int s = 1; s <= e.steps; ++s) {
        const double t = static_cast<double>(s) / e.steps;
        on_cursor(e.x0 + t * (e.x1 - e.x0), e.y0 + t * (e.y1 - e.y0));
      }
      on_mouse_button(button, false, 0);
      break;
    }
    case view::InputKind::Scroll:
      on_scroll(e.scroll);
      break;
    case view::InputKind::Resize: {
      glfwSetWindowSize(window_->handle(), e.width, e.height);
      // Wait (bounded) for the window system to apply it, so the next frame has the new size.
      for (int i = 0; i < 100; ++i) {
        glfwWaitEventsTimeout(0.02);
        int ww = 0, wh = 0;
        glfwGetWindowSize(window_->handle(), &ww, &wh);
        if (ww == e.width && wh == e.height) break;
      }
      settings_changed();
      break;
    }
    case view::InputKind::Quit:
      glfwSetWindowShouldClose(window_->handle(), GLFW_TRUE);
      break;
    }
  }

  void save_png() {
    int fw = 0, fh = 0;
    window_->framebuffer_size(fw, fh);
    if (fw <= 0 || fh <= 0) return;
    const int level = std::min(refinement_->still_level(), refinement_->available_level());
    if (level < 0) {
      std::printf("nothing to save yet: level 0 is still loading\n");
      return;
    }
    const view::RenderRequest full{level, 1.0, level == refinement_->still_level()};
    render::ResolvedFrame rf;
    const render::Image image = render_frame(full, fw, fh, &rf);
    char name[64];
    std::snprintf(name, sizeof name, "view_%03d.png", ++shots_);
    io::write_png(name, image.width, image.height, display_of(image, rf));
    std::printf("wrote %s (%dx%d, still level %d)\n", name, image.width, image.height,
                rf.max_level);
    std::fflush(stdout);
  }

  enum class Drag { None, Orbit, Pan, Zoom };

  const ViewOptions& o_;
  render::Scene scene_;
  amr::Hierarchy h_;
  spatial::KdTreeCache trees_;
  std::optional<spatial::KdTree> lod_tree_; // this frame's, when level of detail is on
  render::FrameDescription base_;
  int component_ = 0;
  render::Camera home_;
  std::optional<view::CameraPath> path_;
  std::vector<view::InputEvent> script_;
  bool scripted_ = false;
  int frames_ = 0;

  std::unique_ptr<view::CameraController> controller_;
  std::unique_ptr<view::Refinement> refinement_;
  std::unique_ptr<view::ProgressiveLoader> loader_;
  std::string loading_text_; // "loading level 2/3, 45 %" while loading, for the title
  double last_title_ = 0.0;
  std::optional<view::TitleFrame> title_frame_; // the last presented frame, for the title
  double budget_ms_ = 0.0;
  std::string front_file_;
  std::vector<render::FrontPoint> front_;
  std::optional<view::TransientChoice> budget_;
  std::string budget_text_;
  std::unique_ptr<vk::Context> ctx_;
  std::shared_ptr<const vk::ValidationLog> log_;
  std::unique_ptr<vk::Window> window_;
  std::unique_ptr<view::FrameSource> source_;
  cluster::RemoteFrameSource* remote_ = nullptr; // source_ where it is remote
  std::optional<std::vector<std::uint8_t>>
      display_; // the last frame's pixels where it came for display

  render::RenderMode mode_ = render::RenderMode::Dvr;
  render::Sampling sampling_ = render::Sampling::Nearest;
  std::optional<view::TfState> tf_; // made once the frame's TF is resolved
  int target_ = 0;
  bool grid_ = false;
  Drag drag_ = Drag::None;
  double cursor_x_ = 0, cursor_y_ = 0;
  int last_patches_ = 0;
  std::uint64_t last_resident_ = 0;
  int shots_ = 0;
  std::vector<WindowEvent> window_events_; // queued by GLFW's callbacks, run between frames
};

void run_view(const ViewOptions& o) {
  const OutputOptions out = output_options(*o.frame);
  if (!out.out.empty() || !out.raw.empty())
    throw DataError("view: --out/--raw are for `render`; use --screenshot FILE (with --frames or "
                    "--camera-path) or the S key");
  render::Scene scene = scene_from_command_line(*o.frame);
  view::check_viewer_options(o, scene);
  std::shared_ptr<const vk::ValidationLog> log;
  {
    Viewer viewer(o, std::move(scene));
    if (o.print_scene) {
      viewer.print_scene();
      return;
    }
    viewer.open();
    log = viewer.validation_log();
    viewer.run();
    viewer.close_gpu();
  }
  // Messages raised while the context was destroyed (leaks) count too.
  if (log && log->count() > 0)
    throw std::runtime_error("view: " + std::to_string(log->count()) +
                             " validation message(s), first: " +
                             (log->kept().empty() ? std::string("?") : log->kept().front()));
}

} // namespace
#endif

void add_view_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("view", "Interactive viewer (GLFW window; multiresolution while moving)");
#ifdef AMRVR_WITH_VULKAN
  auto o = std::make_shared<ViewOptions>();
  o->frame = add_frame_options(*cmd);
  add_budget_options(*cmd, *o->frame);
  cmd->get_option("--budget-ms")
      ->description(
          "frame-time budget while the camera moves: picks the transient level, moving resolution, "
          "samples per cell and sampling from the measured front (--accuracy-front); still frames "
          "stay "
          "full quality");
  cmd->add_option(
      "--transient-level", o->transient_level,
      "max level while the camera moves (default: two below the still level --max-level)");
  cmd->add_option("--moving-scale", o->moving_scale,
                  "image resolution while moving, fraction of the window")
      ->capture_default_str();
  cmd->add_option("--moving-lod", o->moving_lod,
                  "level of detail while the camera moves: each region at the coarsest level whose "
                  "cells project "
                  "to at most PIXELS pixels of the moving frame (0: as still frames, see --lod)")
      ->capture_default_str();
  cmd->add_option("--rest-ms", o->rest_ms, "rest time before refining to full quality, ms")
      ->capture_default_str();
  cmd->add_flag("--intermediate-stage", o->intermediate,
                "after a move, show the transient level at full resolution before the still level");
  cmd->add_flag("--no-vsync", o->no_vsync,
                "present without waiting for vertical sync (mailbox/immediate)");
  cmd->add_flag("--validation", o->validation,
                "Vulkan validation layer on; any message makes the exit status 1");
  cmd->add_flag("--grid-overlay", o->grid, "start with the AMR grid overlay on (key g)");
  cmd->add_option("--camera-path", o->camera_path,
                  "key-frame JSON file driving the camera, one frame per frame number");
  cmd->add_option("--frames", o->frames,
                  "scripted run over frame numbers 0..N-1 (at least the path's and script's), then "
                  "refine to full quality and end");
  cmd->add_option("--input-script", o->input_script,
                  "scripted key/mouse/resize events (see engine/view/input_script.hpp)");
  cmd->add_option("--screenshot", o->screenshot,
                  "scripted runs: PNG of the final full-quality frame as presented");
  cmd->add_option("--frame-times", o->frame_times,
                  "CSV of every presented frame's time, stage, level, scale, size");
  cmd->add_flag("--no-key-list", o->hidden_help, "do not print the key list at start");
  cmd->add_option("--remote", o->remote,
                  "thin client: frames from `amrvr coordinator --serve ENDPOINT` (JPEG while "
                  "moving, PNG at rest); "
                  "the data set argument only gives the structure the camera works in");
  cmd->add_option("--jpeg-quality", o->jpeg_quality,
                  "--remote: JPEG quality 1..100 of moving frames (0: the server's)");
  cmd->add_option("--remote-timeout", o->remote_timeout_s,
                  "--remote: seconds without an answer before the server counts as gone")
      ->capture_default_str();
  add_node_curve_options(*cmd, o->curve);
  // Hidden (no group): a deterministic slow disk for the tests of streamed loading.
  cmd->add_option("--load-delay-ms", o->load_delay_ms, "wait this long before reading each grid")
      ->group("");
  cmd->add_flag("--print-scene", o->print_scene,
                "print the scene the viewer would render and end before any window opens")
      ->group("");
  cmd->callback([o] { run_view(*o); });
#else
  cmd->callback([] {
    throw std::runtime_error(
        "amrvr view needs the Vulkan build (configure with -DAMRVR_WITH_VULKAN=ON)");
  });
#endif
}

} // namespace amrvr::app

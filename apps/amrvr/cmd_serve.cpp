// amrvr serve [DATASET] [frame options] --http HOST:PORT: the browser thin client in one process
// (issue 19). The page and its WebSocket are web::WebServer's; frames are drawn here, on this
// thread, by the same frame sources as `amrvr view` (the Vulkan slicer, or the CPU renderer), from
// the scene the frame options describe with each browser's own view (web/client_view.hpp).
#include "commands.hpp"
#include "frame_options.hpp"
#include "render_device.hpp"
#include "web_cli.hpp"

#include "cluster/local_nodes.hpp"
#include "core/error.hpp"
#include "io/dataset.hpp"
#include "render/level_of_detail.hpp"
#include "spatial/kd_tree_cache.hpp"
#include "view/frame_source.hpp"
#ifdef AMRVR_WITH_VULKAN
#include "vk/renderer_settings.hpp"
#include "vk/slicer_frame_source.hpp"
#endif

#include <memory>
#include <optional>

namespace amrvr::app {

namespace {

// Every browser's frames from one opened data set, one tree per level limit and one frame source.
class LocalRenderer {
public:
  LocalRenderer(render::Scene& scene, bool required)
      : device_(open_render_device(scene, required)),
        h_(std::make_unique<amr::Hierarchy>(io::open_dataset(scene.dataset))), trees_(*h_) {
#ifdef AMRVR_WITH_VULKAN
    if (device_.ctx) {
      source_ = std::make_unique<vk::SlicerFrameSource>(*device_.ctx, *h_,
                                                        vk::slicer_options(scene.renderer));
      return;
    }
#endif
    source_ = std::make_unique<view::CpuFrameSource>(*h_, render::cpu_options(scene.renderer));
  }

  [[nodiscard]] const amr::Hierarchy& hierarchy() const {
    return *h_;
  }
  [[nodiscard]] std::string name() const {
    return source_->name();
  }

  cluster::RenderedImage operator()(const render::Scene& scene) {
    const render::ResolvedFrame rf = render::resolve(render::frame_of(scene, *h_), *h_);
    std::optional<spatial::KdTree> lod_tree;
    const view::FrameInput in{rf,
                              [&]() -> const spatial::KdTree& {
                                if (rf.desc.lod_pixels <= 0.0) return trees_.tree(rf.max_level);
                                lod_tree = render::frame_tree(*h_, rf);
                                return *lod_tree;
                              },
                              scene, false};
    cluster::RenderedImage out;
    out.image = source_->render(in).image;
    out.has_tf = rf.desc.tf.has_value() && !rf.desc.tf->empty();
    return out;
  }

private:
  RenderDevice device_; // before the source, which draws on it
  std::unique_ptr<amr::Hierarchy> h_;
  spatial::KdTreeCache trees_;
  std::unique_ptr<view::FrameSource> source_;
};

void run_serve(const WebCli& o, const FrameOptions& frame) {
  web::WebServerOptions wo = web_server_options(o, "--http");
  render::Scene scene = scene_from_command_line(frame);
  const bool required = renderer_given(frame) || !scene.renderer.device.empty();
  auto renderer = std::make_shared<LocalRenderer>(scene, required);
  web::DataInfo info = web::data_info(scene, renderer->hierarchy());
  const std::string dataset = scene.dataset;
  const std::atomic<bool>& stop = cluster::install_stop_signals();
  web::WebServer server(wo, scene, std::move(info),
                        [renderer](const render::Scene& s) { return (*renderer)(s); });
  announce_web_server("serve", server, wo, dataset + " (" + renderer->name() + ")");
  while (!stop)
    (void)server.poll(std::chrono::milliseconds{50});
}

} // namespace

void add_serve_command(CLI::App& app) {
  auto o = std::make_shared<WebCli>();
  o->http = "127.0.0.1:8080";
  auto* cmd = app.add_subcommand(
      "serve", "Serve DATASET to web browsers: a page and its WebSocket on --http, frames drawn "
               "in this process (JPEG while the camera moves, PNG at rest) until Ctrl-C");
  cmd->add_option("--http", o->http,
                  "HOST:PORT to listen on (port 0: any free one; non-loopback needs --token-file)")
      ->capture_default_str();
  add_web_options(*cmd, *o, "--http");
  auto frame = add_frame_options(*cmd);
  cmd->callback([o, frame] { run_serve(*o, *frame); });
}

} // namespace amrvr::app

// amrvr coordinator --listen ENDPOINT [--nodes N] DATASET [frame options]: waits for N render
// nodes (`amrvr node --connect ...`), renders the frame on them and writes --out/--raw like
// `amrvr render`. With --serve ENDPOINT it then serves frames of DATASET to remote viewers
// (cluster/remote_server.hpp) until SIGINT/SIGTERM. Also the home of what `cluster` and
// `bench cluster` share (cluster_cli.hpp).
#include "cluster_cli.hpp"
#include "commands.hpp"
#include "web_cli.hpp"

#include "cluster/keys.hpp"
#include "cluster/local_nodes.hpp"
#include "cluster/remote_server.hpp"
#include "core/error.hpp"
#include "io/dataset.hpp"

#include <cstdio>
#include <stdexcept>
#include <utility>

namespace amrvr::app {

void add_session_options(CLI::App& cmd, SessionCli& o) {
  cmd.add_option("--decomposition", o.decomposition, "cost-range or domain-block")
      ->capture_default_str();
  cmd.add_option("--compositing", o.compositing,
                 "gather, tree, swap (binary swap) or radix-k (tree/swap/radix-k composite "
                 "between the nodes over their peer sockets)")
      ->capture_default_str();
  cmd.add_option("--frame-timeout", o.frame_timeout_s,
                 "seconds a frame may take before the "
                 "missing nodes are reported")
      ->capture_default_str();
}

cluster::SessionOptions session_options(const SessionCli& o) {
  cluster::SessionOptions s;
  s.decomposition = spatial::parse_decomposition_method(o.decomposition);
  s.compositing = cluster::parse_strategy(o.compositing);
  if (!(o.frame_timeout_s > 0.0))
    throw DataError("--frame-timeout: expected a positive number of seconds");
  s.frame_deadline = std::chrono::milliseconds(static_cast<long long>(o.frame_timeout_s * 1000.0));
  return s;
}

void add_coordinator_curve_options(CLI::App& cmd, CurveCli& o) {
  cmd.add_option("--curve-key", o.key,
                 "CURVE: the coordinator's key file (PREFIX.key from amrvr keygen)");
  cmd.add_option("--allow-nodes", o.allow_nodes,
                 "CURVE: file of render-node public keys let in on --listen (one per line)");
  cmd.add_option("--allow-viewers", o.allow_viewers,
                 "CURVE: file of viewer public keys let in on --serve (one per line)");
  cmd.add_flag("--allow-any-key", o.allow_any_key,
               "CURVE: on a socket without its allow-list, admit every client that knows the "
               "coordinator's public key (public by design: anyone may join; warns)");
  cmd.add_option("--allow", o.allow,
                 "deprecated: one key file for both --allow-nodes and --allow-viewers");
}

void add_node_curve_options(CLI::App& cmd, CurveCli& o) {
  cmd.add_option("--curve-key", o.key,
                 "CURVE: this node's key file (PREFIX.key from amrvr keygen)");
  cmd.add_option("--server-key", o.server_key,
                 "CURVE: the coordinator's public key file (PREFIX.pub)");
}

namespace {

// One socket's side of coordinator_curve: its keys from `file` (and the deprecated --allow), or
// every key holder with --allow-any-key; neither is an error naming `option`.
cluster::CurveSettings server_curve(const cluster::KeyPair& kp, const CurveCli& o,
                                    const std::string& file, const char* option,
                                    const std::string& socket, const char* clients) {
  cluster::CurveSettings c;
  c.public_key = kp.public_key;
  c.secret_key = kp.secret_key;
  for (const std::string& f : {file, o.allow}) {
    if (f.empty()) continue;
    const auto keys = cluster::read_allowed_keys(f); // a file without keys is an error naming it
    c.allowed_clients.insert(c.allowed_clients.end(), keys.begin(), keys.end());
  }
  if (!c.allowed_clients.empty()) return c;
  if (!o.allow_any_key)
    throw DataError(
        socket + ": a CURVE socket needs an allow-list: " + option + " FILE (the " + clients +
        "' public keys), or --allow-any-key to admit anyone who knows the coordinator's "
        "public key");
  std::fprintf(stderr,
               "amrvr coordinator: warning: --allow-any-key: %s admits every client that knows the "
               "coordinator's public key, which is public by design\n",
               socket.c_str());
  c.allow_any_key = true;
  return c;
}

} // namespace

CoordinatorCurve coordinator_curve(const CurveCli& o, const std::string& listen,
                                   const std::string& serve) {
  if (o.key.empty()) {
    for (const auto& [given, name] :
         {std::pair{!o.allow_nodes.empty(), "--allow-nodes"},
          std::pair{!o.allow_viewers.empty(), "--allow-viewers"},
          std::pair{!o.allow.empty(), "--allow"}, std::pair{o.allow_any_key, "--allow-any-key"}})
      if (given) throw DataError(std::string(name) + " needs --curve-key (CURVE)");
    for (const auto& [what, endpoint] :
         {std::pair{"--listen ", listen}, std::pair{"--serve ", serve}})
      if (!endpoint.empty() && !cluster::is_loopback(endpoint))
        throw DataError(what + endpoint +
                        ": not a loopback endpoint; other interfaces need CURVE (--curve-key "
                        "FILE.key, from amrvr keygen, and an allow-list)");
    return {};
  }
  if (serve.empty() && !o.allow_viewers.empty()) throw DataError("--allow-viewers needs --serve");
  if (!o.allow.empty())
    std::fprintf(
        stderr,
        "amrvr coordinator: warning: --allow is deprecated and lets its keys in as nodes and as "
        "viewers; use --allow-nodes and --allow-viewers\n");
  const cluster::KeyPair kp = cluster::read_secret_key_file(o.key);
  CoordinatorCurve out;
  out.nodes =
      server_curve(kp, o, o.allow_nodes, "--allow-nodes", "--listen " + listen, "render nodes");
  if (!serve.empty())
    out.viewers =
        server_curve(kp, o, o.allow_viewers, "--allow-viewers", "--serve " + serve, "viewers");
  return out;
}

void apply_node_curve(const CurveCli& o, cluster::TransportOptions& t) {
  if (o.key.empty() && o.server_key.empty()) return;
  if (o.key.empty() || o.server_key.empty())
    throw DataError("CURVE needs both --curve-key (this node's .key) and --server-key (the "
                    "coordinator's .pub)");
  const cluster::KeyPair kp = cluster::read_secret_key_file(o.key);
  cluster::CurveSettings c;
  c.public_key = kp.public_key;
  c.secret_key = kp.secret_key;
  c.server_public_key = cluster::read_public_key_file(o.server_key);
  t.curve = c;
}

render::Scene cluster_scene(const FrameOptions& frame) {
  render::Scene scene = scene_from_command_line(frame, render::RendererKind::Vulkan);
  if (scene.renderer.name != render::RendererKind::Vulkan)
    throw DataError(std::string("--renderer ") + render::to_string(scene.renderer.name) +
                    ": render nodes draw with the Vulkan slicer (--renderer vulkan)");
  return scene;
}

void render_and_write(cluster::Session& session, const FrameOptions& frame,
                      const cluster::SessionOptions& options) {
  const OutputOptions out = output_options(frame);
  require_image_output(out);
  const render::Scene scene = cluster_scene(frame);
  session.set_options(options);
  cluster::FrameReport rep;
  const render::Image image = session.render(scene, &rep);
  write_image_outputs(out, image, rep.has_tf, scene.frame.background);
  if (out.quiet) return;
  std::printf("%s: %dx%d on %d nodes (%d with work), %s, %s compositing; imbalance %.2f, "
              "%d grid loads for %d grids\n",
              scene.dataset.c_str(), image.width, image.height, rep.nodes, rep.parts,
              spatial::to_string(options.decomposition).c_str(),
              cluster::to_string(options.compositing).c_str(), rep.decomposition.imbalance,
              rep.decomposition.grid_loads, rep.decomposition.distinct_grids);
  std::printf(
      "time: prepare %.3f s, nodes (render + transfer) %.3f s, composite %.3f s, frame %.3f s; "
      "%zu pixel bytes gathered%s\n",
      rep.seconds_prepare, rep.seconds_nodes, rep.seconds_composite, rep.seconds_total,
      rep.bytes_gathered, rep.reassigned > 0 ? " (parts reassigned)" : "");
  if (rep.compositing != "gather")
    std::printf("between nodes (%s): %zu pixel bytes, exchange %.3f s on the slowest node, %d "
                "final pieces\n",
                rep.compositing.c_str(), rep.bytes_exchange, rep.seconds_exchange,
                rep.final_pieces);
  for (const auto& r : rep.retries)
    std::printf("rerun: %s\n", r.c_str());
  if (out.stats)
    for (std::size_t i = 0; i < rep.part_seconds.size(); ++i)
      std::printf("  part %zu: %.3f s, %zu bytes\n", i, rep.part_seconds[i], rep.part_bytes[i]);
}

namespace {

struct CoordinatorCli {
  std::string listen = "tcp://127.0.0.1:5555";
  int nodes = 1;
  double wait_s = 120.0;
  SessionCli session;
  CurveCli curve;
  std::string serve;     // remote viewers' endpoint; empty: render one frame and exit
  int jpeg_quality = 80; // moving frames' JPEG quality when the viewer leaves it to the server
  WebCli web;            // web.http: the browsers' address (--web); empty: no web server
};

// Serves remote viewers (--serve) and browsers (--web) until a stop signal: between frames the
// node socket is tended (heartbeats, joins, deaths), so nodes stay alive while nobody asks for
// anything; the viewers' and browsers' sockets are tended by the servers' own threads, also during
// a frame. With both, the two servers take turns.
void serve_viewers(const CoordinatorCli& o, const FrameOptions& frame, zmq::context_t& ctx,
                   cluster::Coordinator& coordinator, cluster::Session& session,
                   const std::optional<cluster::CurveSettings>& curve,
                   const std::atomic<bool>& stop) {
  const render::Scene scene = cluster_scene(frame);
  std::unique_ptr<cluster::RemoteServer> server;
  if (!o.serve.empty()) {
    cluster::RemoteServerOptions ro;
    ro.curve = curve;
    ro.dataset = scene.dataset;
    ro.default_jpeg_quality = o.jpeg_quality;
    server = std::make_unique<cluster::RemoteServer>(ctx, o.serve,
                                                     cluster::session_renderer(session), ro);
    std::fprintf(stderr, "amrvr coordinator: serving %s to viewers on %s%s\n", ro.dataset.c_str(),
                 server->endpoint().c_str(), curve ? " (CURVE)" : "");
  }
  std::unique_ptr<web::WebServer> browsers;
  if (!o.web.http.empty()) {
    WebCli w = o.web;
    w.jpeg_quality = o.jpeg_quality; // one --jpeg-quality for viewers and browsers
    const web::WebServerOptions wo = web_server_options(w, "--web");
    // The coordinator's copy of the data set: its structure and field range for the pages.
    const amr::Hierarchy h = io::open_dataset(scene.dataset);
    browsers = std::make_unique<web::WebServer>(wo, scene, web::data_info(scene, h),
                                                cluster::session_renderer(session));
    announce_web_server("coordinator", *browsers, wo,
                        scene.dataset + " (" + std::to_string(session.live_nodes()) + " nodes)");
  }
  const bool stats = output_options(frame).stats;
  std::uint64_t frames = 0;
  const auto wait = std::chrono::milliseconds{server && browsers ? 25 : 50};
  while (!stop) {
    (void)coordinator.poll(std::chrono::milliseconds{0});
    if (browsers) (void)browsers->poll(wait);
    if (server && server->poll(wait) && stats && server->stats().frames != frames) {
      frames = server->stats().frames;
      std::fprintf(stderr, "amrvr coordinator: %llu frames served, %llu requests superseded\n",
                   static_cast<unsigned long long>(frames),
                   static_cast<unsigned long long>(server->stats().superseded));
    }
  }
}

void run_coordinator(const CoordinatorCli& o, const FrameOptions& frame) {
  if (o.nodes < 1) throw DataError("--nodes: expected at least 1");
  const cluster::SessionOptions so = session_options(o.session);
  // Bad web options fail before any socket or wait.
  if (!o.web.http.empty()) (void)web_server_options(o.web, "--web");
  if (!o.serve.empty() && !(o.jpeg_quality >= 1 && o.jpeg_quality <= 100))
    throw DataError("--jpeg-quality " + std::to_string(o.jpeg_quality) + ": expected 1..100");
  const CoordinatorCurve curve = coordinator_curve(o.curve, o.listen, o.serve);
  // Bad frame options fail (and --save-scene writes) before any socket or wait, as in `cluster`.
  (void)cluster_scene(frame);
  cluster::TransportOptions t;
  t.curve = curve.nodes;
  const std::atomic<bool>& stop = cluster::install_stop_signals();
  zmq::context_t ctx;
  cluster::Coordinator coordinator(ctx, o.listen, t);
  std::fprintf(stderr, "amrvr coordinator: listening on %s%s; waiting for %d node(s)\n",
               coordinator.endpoint().c_str(), t.curve ? " (CURVE)" : "", o.nodes);
  cluster::Session session(coordinator, so, &stop);
  if (!session.wait_for_nodes(static_cast<std::size_t>(o.nodes),
                              std::chrono::milliseconds(static_cast<long long>(o.wait_s * 1000.0))))
    throw std::runtime_error(stop ? "interrupted"
                                  : "only " + std::to_string(session.live_nodes()) + " of " +
                                        std::to_string(o.nodes) + " nodes joined within " +
                                        std::to_string(o.wait_s) + " s");
  if (o.serve.empty() && o.web.http.empty()) {
    render_and_write(session, frame, so);
    return;
  }
  const OutputOptions out = output_options(frame);
  if (!out.out.empty() || !out.raw.empty()) render_and_write(session, frame, so);
  serve_viewers(o, frame, ctx, coordinator, session, curve.viewers, stop);
}

} // namespace

void add_coordinator_command(CLI::App& app) {
  auto o = std::make_shared<CoordinatorCli>();
  auto* cmd =
      app.add_subcommand("coordinator", "Render one frame on render nodes that connect to "
                                        "ENDPOINT, or serve frames to remote viewers (--serve)");
  cmd->add_option("--listen", o->listen,
                  "ZeroMQ endpoint to bind (tcp://HOST:PORT; non-loopback needs --curve-key)")
      ->capture_default_str();
  cmd->add_option("--nodes", o->nodes, "render nodes to wait for")->capture_default_str();
  cmd->add_option("--wait", o->wait_s, "seconds to wait for the nodes")->capture_default_str();
  cmd->add_option(
      "--serve", o->serve,
      "serve frames of DATASET to `amrvr view --remote` on this ZeroMQ endpoint until "
      "Ctrl-C (JPEG while the camera moves, PNG at rest; non-loopback needs --curve-key)");
  cmd->add_option("--jpeg-quality", o->jpeg_quality,
                  "--serve and --web: JPEG quality (1..100) of moving frames, unless a viewer "
                  "asks for one")
      ->capture_default_str();
  cmd->add_option("--web", o->web.http,
                  "serve DATASET to web browsers: the page and its WebSocket on HOST:PORT "
                  "until Ctrl-C (non-loopback needs --token-file)");
  add_web_options(*cmd, o->web, "--web", false);
  add_session_options(*cmd, o->session);
  add_coordinator_curve_options(*cmd, o->curve);
  auto frame = add_frame_options(*cmd);
  cmd->callback([o, frame] { run_coordinator(*o, *frame); });
}

} // namespace amrvr::app

#pragma once
// The coordinator's frame server for remote viewers (`amrvr coordinator --serve ENDPOINT`, issue 6
// "remote frames for a thin client"): a ZeroMQ ROUTER socket; each viewer is a DEALER
// (remote_client.hpp) speaking remote_protocol.hpp.
//
// Two threads. The socket thread (started by the constructor) alone uses the ROUTER socket: it
// receives requests, answers HEARTBEATs and bad messages at once and forgets silent viewers, so a
// frame that takes longer than a viewer's timeout does not drop the viewer. Rendering stays on
// the thread that calls poll(); finished frames go back to the socket thread over an inproc PAIR
// (ZeroMQ sockets are not thread-safe), requests come the other way through a mutex and a
// condition variable.
//
// Only the latest camera matters. Per viewer the socket thread keeps only its newest REQUEST (the
// older ones are counted as superseded and never rendered); poll() renders one frame: the newest
// request of the viewer that has waited longest.
// A slow link therefore drops intermediate cameras instead of queueing them; on the way back, a
// small send high-water mark and non-blocking sends drop a frame a viewer is not reading rather
// than queue it, so a viewer that stops reading or vanishes never blocks the server (ROUTER drops
// what it cannot route). Moving cameras get JPEG, resting ones lossless PNG (the paper's §4).
//
// Rendering goes through a callable, so the same logic runs on the cluster (session_renderer,
// cluster::Session::render on the nodes) and in tests on the CPU renderer (image_renderer).
//
// Security is the node socket's (transport.hpp): plain TCP only on loopback (the command checks
// with is_loopback), otherwise CURVE with the coordinator's key pair. The viewers' allow-list is
// options.curve's, checked by the context's ZapHandler in the socket's own domain (kZapViewers),
// so a node's key is refused here and a viewer's key on the node socket.
#include "cluster/remote_protocol.hpp"
#include "cluster/transport.hpp"
#include "render/frame.hpp"
#include "render/scene.hpp"

#include <zmq.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace amrvr::cluster {

class Session;

// What the server needs from a renderer: the premultiplied image and whether the frame had a
// transfer function (display conversion, render::to_display_rgba8).
struct RenderedImage {
  render::Image image;
  bool has_tf = true;
};
using RemoteRenderFn = std::function<RenderedImage(const render::Scene&)>;

// Renders on the session's nodes (Session::render). A scene whose renderer is not "vulkan" is a
// DataError (the nodes draw with the slicer).
[[nodiscard]] RemoteRenderFn session_renderer(Session& session);
// Any `Image(const Scene&)` callable (tests: the CPU renderer). has_tf: dvr always has one (the
// default), emission/mip only when the scene names one, as render::frame_of decides.
[[nodiscard]] RemoteRenderFn image_renderer(std::function<render::Image(const render::Scene&)> f);

// A rendered frame as a remote viewer shows it: display pixels (render::to_display_rgba8, opaque,
// so RGB) encoded as JPEG while the camera moves and as lossless PNG at rest (the paper's §4).
// The ZeroMQ server and the web server (web/web_server.hpp) both encode through here.
struct EncodedFrame {
  remote::Encoding encoding = remote::Encoding::Png;
  std::string bytes;
};
[[nodiscard]] EncodedFrame encode_frame(const RenderedImage& r, const render::Vec3& background,
                                        bool moving, int jpeg_quality, int png_level);

struct RemoteServerOptions {
  std::optional<CurveSettings> curve; // server key pair and the viewers' allow-list
  remote::Limits limits;
  // Non-empty: every request renders this data set, whatever its scene says, so a viewer cannot
  // make the coordinator open other paths. Requests naming a transfer-function *file* are refused
  // for the same reason (send the TF inline: "points").
  std::string dataset;
  int default_jpeg_quality = 80; // when a REQUEST says 0
  int png_compression_level = 3; // zlib level of lossless frames (speed over size)
  int send_hwm = 2;              // frames queued per viewer before newer ones are dropped
  std::chrono::milliseconds client_expiry{60000}; // viewers silent this long are forgotten
  std::function<void(std::string_view)> log;      // stderr when empty; called from both threads
};

struct RemoteServerStats {
  std::uint64_t frames = 0;     // FRAMEs rendered and sent
  std::uint64_t superseded = 0; // REQUESTs dropped unrendered because a newer one came
  std::uint64_t rejected = 0;   // malformed / wrong-version messages (answered with ERROR)
  std::uint64_t failed = 0;     // requests answered with ERROR (bad scene, render failure)
};

class RemoteServer {
public:
  // Binds `endpoint` (loopback with a free port by default), reads back the bound endpoint and
  // starts the socket thread.
  RemoteServer(zmq::context_t& ctx, const std::string& endpoint, RemoteRenderFn render,
               RemoteServerOptions options = {});
  ~RemoteServer(); // stops and joins the socket thread
  RemoteServer(const RemoteServer&) = delete;
  RemoteServer& operator=(const RemoteServer&) = delete;
  [[nodiscard]] const std::string& endpoint() const { return endpoint_; }

  // Waits at most `timeout` for a request, then renders and sends at most one frame on the
  // calling thread. Returns true if it rendered (or answered a request with ERROR). Call it in a
  // loop from one thread; between calls the coordinator tends its nodes.
  bool poll(std::chrono::milliseconds timeout);

  [[nodiscard]] RemoteServerStats stats() const;
  [[nodiscard]] std::size_t clients() const;

private:
  struct Client {
    std::optional<remote::Request> pending;
    Clock::time_point arrived; // of the pending request
    Clock::time_point last_seen;
    std::uint32_t superseded = 0; // since the last FRAME to this client
  };
  // The socket thread.
  void tend();
  void handle(std::vector<std::string> parts);
  void reply(const std::string& client, const remote::Message& m); // on the ROUTER
  // The caller's thread.
  bool render_one(std::unique_lock<std::mutex>& lock);
  void post(const std::string& client, const remote::Message& m); // via the PAIR
  void log(const std::string& line) const;

  RemoteRenderFn render_;
  RemoteServerOptions options_;
  std::optional<ZapDomain> zap_; // before the sockets: outlives them
  zmq::socket_t socket_;         // the ROUTER: socket thread only
  zmq::socket_t outbox_;         // PAIR, caller's end: frames to send
  zmq::socket_t outbox_in_;      // PAIR, socket thread's end
  std::string endpoint_;
  mutable std::mutex mutex_; // guards clients_ and stats_
  std::condition_variable requested_;
  std::map<std::string, Client> clients_; // by ROUTER routing id
  RemoteServerStats stats_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// The scene a REQUEST asks for: its JSON parsed (DataError naming "viewer request N"), the size
// taken from the header, the data set pinned when `dataset` is non-empty, TF files refused.
[[nodiscard]] render::Scene scene_of_request(const remote::Request& r, const std::string& dataset);

} // namespace amrvr::cluster

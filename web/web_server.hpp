#pragma once
// The web server of the browser thin client (issue 19): one HTTP port that serves the embedded
// page (page_assets.hpp), 404 for every other path, and a WebSocket at /ws over which each
// browser sends its view's events (client_view.hpp) and receives frames.
//
// Threads. Network I/O runs on the server's own threads (Boost.Asio, `io_threads` of them, each
// connection on its own strand); rendering stays on the thread that calls poll(), as with the
// ZeroMQ RemoteServer, so the coordinator can tend its nodes between frames. The network threads
// never wait for a render, and poll() never waits for the network: a finished frame is posted to
// its connection, which sends it when the previous write is done. A connection keeps at most one
// frame waiting (a newer one replaces it) and a bounded number of text messages, so a slow browser
// gets fewer frames instead of a growing queue, and a vanished one is forgotten when its socket
// fails or goes quiet (WebSocket pings), without stalling anybody else.
//
// Fairness. Only each browser's newest event is rendered (older ones are superseded); poll()
// serves the browsers in turn (round robin over those with a newer event than their last frame).
//
// Frames go out as binary messages: a little-endian u32 header length, the header as JSON
// ({"type": "frame", "id", "encoding": "jpeg"|"png", "width", "height", "render_ms",
// "encode_ms", "queued_ms", "superseded", "view": ClientView::to_json()}) and the image bytes:
// JPEG at moving_scale of the canvas while the camera moves, PNG at full size at rest.
// Text messages go out as JSON: "hello" on connect, "error" for a bad event (to that browser
// only; its view is unchanged) or a scene that cannot be rendered.
#include "cluster/remote_server.hpp"
#include "render/scene.hpp"
#include "web/access.hpp"
#include "web/client_view.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace amrvr::web {

struct WebServerOptions {
  HttpAddress address{"127.0.0.1", 8080}; // port 0: any free port (port() says which)
  std::string token;                      // non-empty: /ws?token= must equal it
  std::string tls_cert, tls_key;          // PEM files: HTTPS and WSS only
  int io_threads = 2;
  std::size_t max_message_bytes = 16384; // an event; larger ones close the connection
  std::size_t max_request_bytes = 8192;  // an HTTP request's header
  ClientLimits limits;
  double moving_scale = 0.5; // moving frames' size relative to the canvas
  int jpeg_quality = 80;
  int png_level = 3;
  std::size_t max_clients = 64;
  std::function<void(std::string_view)> log; // stderr when empty; called from any thread
};

struct WebServerStats {
  std::uint64_t frames = 0;     // frames rendered and handed to a connection
  std::uint64_t superseded = 0; // events overtaken by a newer one before their render
  std::uint64_t rejected = 0;   // bad events (answered with an error)
  std::uint64_t failed = 0;     // renders that failed (answered with an error)
  std::uint64_t dropped = 0;    // frames replaced by a newer one before a slow browser took them
  std::uint64_t refused = 0;    // WebSocket upgrades refused (token, path, too many clients)
};

class WebServer {
public:
  // Binds the address and starts the network threads. `base` is the served scene (its data set
  // is the only one any browser sees), `info` its facts (data_info).
  WebServer(WebServerOptions options, render::Scene base, DataInfo info,
            cluster::RemoteRenderFn render);
  ~WebServer(); // closes every connection and joins the network threads
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  [[nodiscard]] unsigned short port() const;

  // Waits at most `timeout` for an event, then renders and sends at most one frame on the calling
  // thread. True if it rendered (or answered with an error).
  bool poll(std::chrono::milliseconds timeout);

  [[nodiscard]] WebServerStats stats() const;
  [[nodiscard]] std::size_t clients() const;

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

} // namespace amrvr::web

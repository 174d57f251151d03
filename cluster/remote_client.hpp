#pragma once
// The viewer's side of remote frames (`amrvr view --remote ENDPOINT`): a ZeroMQ DEALER talking
// remote_protocol.hpp to a RemoteServer (`amrvr coordinator --serve`). Built for a render loop:
// nothing blocks longer than the timeout poll() is given.
//
// Only the latest camera matters. At most one request is in flight; request() while one is in
// flight only replaces the pending request (the one sent when the in-flight one is answered), so
// on a slow link intermediate cameras are dropped on this side, never queued. poll() keeps only
// the newest frame and decodes only that one. The client sends a HEARTBEAT every heartbeat
// interval, also while a request is in flight (the server answers them while it renders); when
// the server has answered nothing for `timeout` while a request or heartbeat was outstanding,
// poll() throws RemoteError ("no answer from the server at
// ...") and starts afresh on a new socket (the next request() tries again).
//
//   cluster::RemoteClient client("tcp://127.0.0.1:5556");
//   each frame:  if (camera changed) client.request(scene, /*moving=*/true);
//                if (camera came to rest) client.request(scene, /*moving=*/false);
//                if (auto f = client.poll()) show(f->width, f->height, f->rgba);
#include "cluster/remote_protocol.hpp"
#include "cluster/transport.hpp"
#include "render/scene.hpp"

#include <zmq.hpp>

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace amrvr::cluster {

// The server is dead or unreachable, answered the newest request with ERROR, or sent a frame
// that does not decode. what() says which, naming the endpoint.
class RemoteError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

struct RemoteClientOptions {
  // CURVE: public_key/secret_key (this viewer's pair) and server_public_key (the coordinator's).
  std::optional<CurveSettings> curve;
  remote::Limits limits;
  std::chrono::milliseconds timeout{15000};  // silence while waiting: the server is dead
  std::chrono::milliseconds heartbeat{1000}; // idle: ask the server every this often
  int jpeg_quality = 0;                      // 1..100 for moving frames; 0: the server's default
};

struct RemoteFrame {
  std::uint64_t request_id = 0; // the request() this answers
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba; // width·height·4, row 0 at the top, alpha 255
  remote::Encoding encoding = remote::Encoding::Png; // Jpeg: a moving frame; Png: lossless
  std::size_t encoded_bytes = 0;
  std::uint32_t superseded = 0;    // requests the server dropped unrendered before this one
  double render_seconds = 0.0;     // at the server
  double encode_seconds = 0.0;     // at the server
  double queued_seconds = 0.0;     // at the server, waiting for an earlier frame
  double round_trip_seconds = 0.0; // here: request sent to frame decoded
};

class RemoteClient {
public:
  // Connects (asynchronously: an absent server shows as a timeout). Owns its ZeroMQ context.
  explicit RemoteClient(std::string endpoint, RemoteClientOptions options = {});
  ~RemoteClient(); // says BYE
  RemoteClient(const RemoteClient&) = delete;
  RemoteClient& operator=(const RemoteClient&) = delete;

  // Never blocks. Sends the scene (size and all, as scene_to_json writes it) at once when nothing
  // is in flight, else keeps it as the pending request, replacing an older pending one. `moving`:
  // JPEG; otherwise lossless PNG. Returns the request id (increasing).
  std::uint64_t request(const render::Scene& scene, bool moving);

  // Waits at most `timeout` (0: only looks) for the server; sends the pending request once the
  // in-flight one is answered; returns the newest frame received since the last call, decoded,
  // or nothing. Throws RemoteError as described above.
  std::optional<RemoteFrame> poll(std::chrono::milliseconds timeout = std::chrono::milliseconds{0});

  [[nodiscard]] bool busy() const { return in_flight_.has_value() || pending_.has_value(); }
  [[nodiscard]] const std::string& endpoint() const { return endpoint_; }
  [[nodiscard]] std::uint64_t requests_sent() const { return sent_; }
  // request() calls replaced by a newer one before they were sent.
  [[nodiscard]] std::uint64_t requests_superseded() const { return superseded_; }

private:
  struct InFlight {
    std::uint64_t id = 0;
    Clock::time_point sent;
  };
  void open();
  void send(const remote::Message& m);
  void send_request(remote::Request r);
  [[noreturn]] void fail(const std::string& what);

  std::string endpoint_;
  RemoteClientOptions options_;
  zmq::context_t ctx_;
  zmq::socket_t socket_;
  std::uint64_t next_id_ = 1;
  std::optional<InFlight> in_flight_;
  std::optional<remote::Request> pending_;
  bool heartbeat_outstanding_ = false;
  Clock::time_point waiting_since_; // when the oldest unanswered message went out
  Clock::time_point next_heartbeat_;
  std::uint64_t sent_ = 0;
  std::uint64_t superseded_ = 0;
};

} // namespace amrvr::cluster

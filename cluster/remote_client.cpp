#include "cluster/remote_client.hpp"

#include "io/jpeg.hpp"
#include "io/png_memory.hpp"

#include <algorithm>
#include <cerrno>

namespace amrvr::cluster {
namespace {

double seconds(std::uint64_t us) {
  return static_cast<double>(us) * 1e-6;
}

} // namespace

RemoteClient::RemoteClient(std::string endpoint, RemoteClientOptions options)
    : endpoint_(std::move(endpoint)), options_(std::move(options)) {
  if (options_.jpeg_quality < 0 || options_.jpeg_quality > 100)
    throw DataError("remote JPEG quality " + std::to_string(options_.jpeg_quality) +
                    ": expected 1..100 (0: the server's default)");
  open();
}

RemoteClient::~RemoteClient() {
  try {
    send(remote::Bye{});
    socket_.set(zmq::sockopt::linger, 200); // let the BYE go out, boundedly
    socket_.close();
  } catch (const zmq::error_t&) {
  }
}

void RemoteClient::open() {
  socket_ = zmq::socket_t(ctx_, zmq::socket_type::dealer);
  socket_.set(zmq::sockopt::linger, 0);
  socket_.set(zmq::sockopt::maxmsgsize,
              static_cast<std::int64_t>(options_.limits.max_image_bytes) + 4096);
  if (options_.curve) {
    set_curve_client(socket_, *options_.curve, options_.curve->server_public_key, "viewer",
                     "coordinator public key");
  }
  try {
    socket_.connect(endpoint_);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("remote viewer: cannot connect to " + endpoint_ + ": " + e.what());
  }
  in_flight_.reset();
  heartbeat_outstanding_ = false;
  next_heartbeat_ = Clock::now(); // the first poll asks at once: an absent server shows early
}

void RemoteClient::send(const remote::Message& m) {
  const Frames frames = remote::encode(m, options_.limits);
  const bool was_waiting = in_flight_.has_value() || heartbeat_outstanding_;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto more = i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
    (void)socket_.send(zmq::buffer(frames[i]), more | zmq::send_flags::dontwait);
  }
  if (!was_waiting) waiting_since_ = Clock::now();
}

void RemoteClient::send_request(remote::Request r) {
  const InFlight sent{r.request_id, Clock::now()}; // before the send: the reply may beat us
  send(r);
  in_flight_ = sent;
  ++sent_;
}

void RemoteClient::fail(const std::string& what) {
  pending_.reset();
  open(); // a fresh socket: nothing stale of the old conversation can arrive later
  throw RemoteError("remote viewer (" + endpoint_ + "): " + what);
}

std::uint64_t RemoteClient::request(const render::Scene& scene, bool moving) {
  const auto dim_ok = [&](int v) {
    return v >= 1 && static_cast<std::uint32_t>(v) <= options_.limits.max_image_dim;
  };
  if (!dim_ok(scene.frame.width) || !dim_ok(scene.frame.height))
    throw DataError("remote frame size " + std::to_string(scene.frame.width) + "x" +
                    std::to_string(scene.frame.height) + ": expected 1.." +
                    std::to_string(options_.limits.max_image_dim) + " per axis");
  remote::Request r;
  r.request_id = next_id_++;
  r.width = static_cast<std::uint32_t>(scene.frame.width);
  r.height = static_cast<std::uint32_t>(scene.frame.height);
  r.moving = moving;
  r.jpeg_quality = static_cast<std::uint8_t>(options_.jpeg_quality);
  r.scene = render::scene_to_json(scene);
  if (r.scene.size() > options_.limits.max_scene_bytes)
    throw DataError("remote request: scene JSON of " + std::to_string(r.scene.size()) +
                    " bytes exceeds the limit of " +
                    std::to_string(options_.limits.max_scene_bytes));
  const std::uint64_t id = r.request_id;
  if (in_flight_) {
    if (pending_) ++superseded_;
    pending_ = std::move(r);
  } else {
    send_request(std::move(r));
  }
  return id;
}

std::optional<RemoteFrame> RemoteClient::poll(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  std::vector<std::string> parts;
  for (;;) {
    std::optional<remote::Frame> newest;
    Clock::time_point newest_sent{};
    std::string error;
    while (recv_parts(socket_, parts)) {
      remote::Message m;
      try {
        m = remote::decode(parts, options_.limits);
      } catch (const ProtocolError& e) {
        error = std::string("malformed message from the server: ") + e.what();
        continue;
      }
      // Anything from the server is a sign of life.
      waiting_since_ = Clock::now();
      if (std::holds_alternative<remote::Heartbeat>(m)) {
        heartbeat_outstanding_ = false;
      } else if (auto* f = std::get_if<remote::Frame>(&m)) {
        // With one request in flight a frame answers it; anything else is stale.
        if (in_flight_ && f->request_id == in_flight_->id) {
          newest_sent = in_flight_->sent;
          newest = std::move(*f);
          in_flight_.reset();
        }
      } else if (auto* e = std::get_if<remote::Error>(&m)) {
        if (in_flight_ && e->request_id == in_flight_->id) in_flight_.reset();
        if (e->request_id == 0 || !in_flight_) error = "server error: " + e->message;
      }
    }
    if (!in_flight_ && pending_) {
      send_request(std::move(*pending_));
      pending_.reset();
    }
    if (!error.empty()) throw RemoteError("remote viewer (" + endpoint_ + "): " + error);
    if (newest) {
      RemoteFrame out;
      const std::string origin =
          "frame " + std::to_string(newest->request_id) + " from " + endpoint_;
      const std::size_t max_pixels =
          std::size_t{options_.limits.max_image_dim} * options_.limits.max_image_dim;
      io::Rgba8Image img;
      try {
        img = newest->encoding == remote::Encoding::Jpeg
                  ? io::decode_jpeg(newest->image, origin, max_pixels)
                  : io::decode_png(newest->image, origin, max_pixels);
      } catch (const DataError& e) {
        throw RemoteError(e.what());
      }
      if (img.width != static_cast<int>(newest->width) ||
          img.height != static_cast<int>(newest->height))
        throw RemoteError(origin + ": the image is " + std::to_string(img.width) + "x" +
                          std::to_string(img.height) + ", the header says " +
                          std::to_string(newest->width) + "x" + std::to_string(newest->height));
      out.request_id = newest->request_id;
      out.width = img.width;
      out.height = img.height;
      out.rgba = std::move(img.rgba);
      out.encoding = newest->encoding;
      out.encoded_bytes = newest->image.size();
      out.superseded = newest->superseded;
      out.render_seconds = seconds(newest->render_us);
      out.encode_seconds = seconds(newest->encode_us);
      out.queued_seconds = seconds(newest->queued_us);
      out.round_trip_seconds = std::chrono::duration<double>(Clock::now() - newest_sent).count();
      return out;
    }

    auto now = Clock::now();
    // Also while a request is in flight: the server's socket thread answers heartbeats during a
    // long frame, so only a silent server, not a slow frame, runs out the timeout.
    if (!heartbeat_outstanding_ && now >= next_heartbeat_) {
      send(remote::Heartbeat{});
      heartbeat_outstanding_ = true;
      next_heartbeat_ = now + options_.heartbeat;
    }
    const bool waiting = in_flight_.has_value() || heartbeat_outstanding_;
    if (waiting && now - waiting_since_ >= options_.timeout)
      fail(
          "no answer from the server for " +
          std::to_string(
              std::chrono::duration_cast<std::chrono::milliseconds>(now - waiting_since_).count()) +
          " ms (is `amrvr coordinator --serve` running there?)");
    if (now >= deadline) return std::nullopt;
    auto wake = std::min(deadline, waiting ? waiting_since_ + options_.timeout : deadline);
    if (!heartbeat_outstanding_) wake = std::min(wake, next_heartbeat_);
    const auto ms = std::chrono::ceil<std::chrono::milliseconds>(wake - now);
    zmq_pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
    try {
      (void)zmq::poll(items, 1, std::max(ms, std::chrono::milliseconds{0}));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
    }
  }
}

} // namespace amrvr::cluster

#include "cluster/remote_server.hpp"

#include "cluster/session.hpp"
#include "io/jpeg.hpp"
#include "io/png_memory.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <iostream>

namespace amrvr::cluster {
namespace {

std::uint64_t micros(Clock::duration d) {
  return static_cast<std::uint64_t>(
      std::max<std::int64_t>(0, std::chrono::duration_cast<std::chrono::microseconds>(d).count()));
}

std::string printable_id(const std::string& id) {
  return printable(id);
}

// dontwait everywhere: a full pipe (a viewer not reading) or a vanished viewer drops the
// message; nothing waits for a viewer.
void send_to(zmq::socket_t& s, const std::string& client, const Frames& frames) {
  if (!s.send(zmq::buffer(client), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto more = i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
    (void)s.send(zmq::buffer(frames[i]), more | zmq::send_flags::dontwait);
  }
}

} // namespace

RemoteRenderFn session_renderer(Session& session) {
  return [&session](const render::Scene& scene) {
    if (scene.renderer.name != render::RendererKind::Vulkan)
      throw DataError(
          std::string("renderer.name: the cluster's nodes draw with \"vulkan\", got \"") +
          render::to_string(scene.renderer.name) + "\"");
    FrameReport rep;
    RenderedImage out;
    out.image = session.render(scene, &rep);
    out.has_tf = rep.has_tf;
    return out;
  };
}

RemoteRenderFn image_renderer(std::function<render::Image(const render::Scene&)> f) {
  return [f = std::move(f)](const render::Scene& scene) {
    RenderedImage out;
    out.image = f(scene);
    out.has_tf = scene.tf.has_value() || scene.frame.tf.has_value() ||
                 scene.frame.mode == render::RenderMode::Dvr;
    return out;
  };
}

EncodedFrame encode_frame(const RenderedImage& r, const render::Vec3& background, bool moving,
                          int jpeg_quality, int png_level) {
  const std::vector<std::uint8_t> rgba = render::to_display_rgba8(r.image, !r.has_tf, background);
  // Display pixels are opaque (composited over the background): send RGB.
  std::vector<std::uint8_t> rgb(rgba.size() / 4 * 3);
  for (std::size_t p = 0, q = 0; p < rgba.size(); p += 4, q += 3) {
    rgb[q] = rgba[p];
    rgb[q + 1] = rgba[p + 1];
    rgb[q + 2] = rgba[p + 2];
  }
  EncodedFrame out;
  if (moving) {
    out.encoding = remote::Encoding::Jpeg;
    out.bytes = io::encode_jpeg(r.image.width, r.image.height, 3, rgb, jpeg_quality);
  } else {
    out.encoding = remote::Encoding::Png;
    out.bytes = io::encode_png(r.image.width, r.image.height, 3, rgb, png_level);
  }
  return out;
}

render::Scene scene_of_request(const remote::Request& r, const std::string& dataset) {
  const std::string origin = "viewer request " + std::to_string(r.request_id);
  // No base folder: relative paths stay relative to the server's working directory, and the data
  // set is replaced below anyway when the server pins one.
  render::Scene s = render::scene_from_json(r.scene, origin);
  if (s.tf && !s.tf->file.empty())
    throw DataError(origin + ": transfer_function.file: a viewer cannot name files on the server; "
                             "send the transfer function inline (\"points\")");
  if (!dataset.empty()) s.dataset = dataset;
  s.frame.width = static_cast<int>(r.width);
  s.frame.height = static_cast<int>(r.height);
  return s;
}

RemoteServer::RemoteServer(zmq::context_t& ctx, const std::string& endpoint, RemoteRenderFn render,
                           RemoteServerOptions options)
    : render_(std::move(render)), options_(std::move(options)) {
  AMRVR_ASSERT(render_ != nullptr);
  AMRVR_ASSERT(options_.default_jpeg_quality >= 1 && options_.default_jpeg_quality <= 100);
  if (options_.curve) {
    const CurveSettings& c = *options_.curve;
    if (c.public_key.size() != 40 || c.secret_key.size() != 40)
      throw std::runtime_error("remote server CURVE: expected 40-character Z85 keys");
    zap_.emplace(ctx, kZapViewers, c, [this](const std::string& line) { log(line); });
  }
  socket_ = zmq::socket_t(ctx, zmq::socket_type::router);
  socket_.set(zmq::sockopt::linger, 0);
  // A request is a header and a scene: bound every inbound part by the scene limit plus slack.
  socket_.set(zmq::sockopt::maxmsgsize,
              static_cast<std::int64_t>(options_.limits.max_scene_bytes) + 4096);
  socket_.set(zmq::sockopt::sndhwm, std::max(1, options_.send_hwm));
  if (options_.curve) {
    socket_.set(zmq::sockopt::curve_server, true);
    socket_.set(zmq::sockopt::curve_publickey, options_.curve->public_key);
    socket_.set(zmq::sockopt::curve_secretkey, options_.curve->secret_key);
    socket_.set(zmq::sockopt::zap_domain, kZapViewers);
  }
  try {
    socket_.bind(endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("remote server: cannot bind " + endpoint + ": " + e.what());
  }
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
  // The outbox: this object's address names it, unique in the context while the object lives.
  const std::string outbox =
      "inproc://amrvr-remote-outbox-" + std::to_string(reinterpret_cast<std::uintptr_t>(this));
  outbox_in_ = zmq::socket_t(ctx, zmq::socket_type::pair);
  outbox_in_.set(zmq::sockopt::linger, 0);
  outbox_in_.bind(outbox);
  outbox_ = zmq::socket_t(ctx, zmq::socket_type::pair);
  outbox_.set(zmq::sockopt::linger, 0);
  outbox_.connect(outbox);
  thread_ = std::thread([this] { tend(); });
}

RemoteServer::~RemoteServer() {
  stop_ = true;
  thread_.join();
  outbox_.close();
  outbox_in_.close();
  socket_.close(); // before the ZAP handler goes
}

void RemoteServer::log(const std::string& line) const {
  if (options_.log)
    options_.log(line);
  else
    std::cerr << "amrvr coordinator (viewers): " << line << '\n';
}

RemoteServerStats RemoteServer::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

std::size_t RemoteServer::clients() const {
  const std::lock_guard lock(mutex_);
  return clients_.size();
}

void RemoteServer::reply(const std::string& client, const remote::Message& m) {
  send_to(socket_, client, remote::encode(m, options_.limits));
}

void RemoteServer::post(const std::string& client, const remote::Message& m) {
  send_to(outbox_, client, remote::encode(m, options_.limits));
}

void RemoteServer::handle(std::vector<std::string> parts) {
  if (parts.empty()) return;
  const std::string id = std::move(parts.front());
  const Frames frames(std::make_move_iterator(parts.begin() + 1),
                      std::make_move_iterator(parts.end()));
  const auto now = Clock::now();
  remote::Message m;
  try {
    m = remote::decode(frames, options_.limits);
  } catch (const ProtocolError& e) {
    {
      const std::lock_guard lock(mutex_);
      ++stats_.rejected;
    }
    log("rejected a message from viewer " + printable_id(id) + ": " + e.what());
    // Never answer what looks like an ERROR: two peers of different versions would bounce
    // ERRORs forever.
    const bool looks_like_error = frames.size() >= 2 && frames[1].size() == 1 &&
                                  static_cast<std::uint8_t>(frames[1][0]) ==
                                      static_cast<std::uint8_t>(remote::Command::Error);
    if (!looks_like_error) reply(id, remote::error_reply(e));
    return;
  }
  switch (remote::command_of(m)) {
  case remote::Command::Request: {
    {
      const std::lock_guard lock(mutex_);
      Client& c = clients_[id];
      c.last_seen = now;
      auto& r = std::get<remote::Request>(m);
      if (c.pending) {
        ++c.superseded;
        ++stats_.superseded;
      }
      c.pending = std::move(r);
      c.arrived = now;
    }
    requested_.notify_one();
    return;
  }
  case remote::Command::Heartbeat: {
    {
      const std::lock_guard lock(mutex_);
      clients_[id].last_seen = now;
    }
    reply(id, remote::Heartbeat{});
    return;
  }
  case remote::Command::Bye: {
    const std::lock_guard lock(mutex_);
    clients_.erase(id);
    return;
  }
  case remote::Command::Error:
    log("viewer " + printable_id(id) + " reported: " + std::get<remote::Error>(m).message);
    return;
  case remote::Command::Frame: {
    {
      const std::lock_guard lock(mutex_);
      ++stats_.rejected;
    }
    reply(id, remote::Error{remote::ErrorCode::Unexpected, 0, "FRAME sent to the server"});
    return;
  }
  }
}

void RemoteServer::tend() {
  std::vector<std::string> parts;
  while (!stop_) {
    try {
      zmq_pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0},
                                {outbox_in_.handle(), 0, ZMQ_POLLIN, 0}};
      // The timeout only bounds how long the destructor waits for this thread.
      try {
        (void)zmq::poll(items, 2, std::chrono::milliseconds{50});
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
      }
      // Bounded: a flooding viewer cannot keep frames from going out.
      for (int i = 0; i < 10000 && recv_parts(socket_, parts); ++i)
        handle(std::move(parts));
      while (recv_parts(outbox_in_, parts)) {
        const std::string id = std::move(parts.front());
        send_to(socket_, id,
                Frames(std::make_move_iterator(parts.begin() + 1),
                       std::make_move_iterator(parts.end())));
      }
      const auto now = Clock::now();
      const std::lock_guard lock(mutex_);
      std::erase_if(clients_, [&](const auto& kv) {
        return !kv.second.pending && now - kv.second.last_seen >= options_.client_expiry;
      });
    } catch (const std::exception& e) {
      // This thread must not end while the server lives: log and go on.
      log(std::string("socket thread: ") + e.what());
    }
  }
}

bool RemoteServer::render_one(std::unique_lock<std::mutex>& lock) {
  auto next = clients_.end();
  for (auto it = clients_.begin(); it != clients_.end(); ++it)
    if (it->second.pending && (next == clients_.end() || it->second.arrived < next->second.arrived))
      next = it;
  if (next == clients_.end()) return false;
  const std::string id = next->first;
  Client& c = next->second;
  const remote::Request req = std::move(*c.pending);
  c.pending.reset();
  const auto start = Clock::now();
  const std::uint64_t queued_us = micros(start - c.arrived);
  const std::uint32_t superseded = c.superseded;
  c.superseded = 0;
  lock.unlock(); // the socket thread goes on receiving and answering heartbeats meanwhile

  const auto fail = [&](remote::ErrorCode code, const std::string& what) {
    {
      const std::lock_guard relock(mutex_);
      ++stats_.failed;
    }
    post(id, remote::Error{code, req.request_id, what});
  };
  remote::Frame frame;
  try {
    const render::Scene scene = scene_of_request(req, options_.dataset);
    const RenderedImage r = render_(scene);
    AMRVR_ASSERT(r.image.width == scene.frame.width && r.image.height == scene.frame.height);
    const auto rendered = Clock::now();
    frame.request_id = req.request_id;
    frame.width = req.width;
    frame.height = req.height;
    frame.superseded = superseded;
    EncodedFrame encoded =
        encode_frame(r, scene.frame.background, req.moving,
                     req.jpeg_quality != 0 ? req.jpeg_quality : options_.default_jpeg_quality,
                     options_.png_compression_level);
    frame.encoding = encoded.encoding;
    frame.image = std::move(encoded.bytes);
    frame.render_us = micros(rendered - start);
    frame.encode_us = micros(Clock::now() - rendered);
    frame.queued_us = queued_us;
  } catch (const DataError& e) {
    log("viewer " + printable_id(id) + " request " + std::to_string(req.request_id) + ": " +
        e.what());
    fail(remote::ErrorCode::BadRequest, e.what());
    return true;
  } catch (const std::exception& e) {
    log("viewer " + printable_id(id) + " request " + std::to_string(req.request_id) +
        ": render failed: " + e.what());
    fail(remote::ErrorCode::RenderFailed, e.what());
    return true;
  }
  if (frame.image.size() > options_.limits.max_image_bytes) {
    fail(remote::ErrorCode::RenderFailed,
         "encoded frame of " + std::to_string(frame.image.size()) + " bytes exceeds the limit");
    return true;
  }
  {
    const std::lock_guard relock(mutex_);
    ++stats_.frames;
  }
  post(id, frame);
  return true;
}

bool RemoteServer::poll(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  (void)requested_.wait_for(lock, timeout, [this] {
    return std::any_of(clients_.begin(), clients_.end(),
                       [](const auto& kv) { return kv.second.pending.has_value(); });
  });
  return render_one(lock);
}

} // namespace amrvr::cluster

// The remote frame server and client (cluster/remote_server.hpp, remote_client.hpp) with the CPU
// renderer behind the server's callable, so no GPU and no nodes are needed. Oracle: the same CPU
// render converted for display in this process (lossless frames must equal it exactly; JPEG frames
// within a stated PSNR). Also: stale requests dropped (20 fast requests, fewer renders, the last
// one answered), a viewer that stops reading or vanishes, malformed messages and bad scenes
// answered with ERROR without disturbing other viewers, a dead server noticed by the client, a
// frame slower than the client's timeout that keeps the client (heartbeats answered meanwhile),
// and CURVE refusing a viewer without an allowed key.
#include "cluster/keys.hpp"
#include "cluster/remote_client.hpp"
#include "cluster/remote_server.hpp"
#include "io/dataset.hpp"
#include "io/jpeg.hpp"
#include "io/png_memory.hpp"
#include "render/cpu_renderer.hpp"
#include "reported_ms.hpp"
#include "spatial/kd_tree.hpp"
#include "support/image_compare.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

using namespace amrvr;
using namespace amrvr::cluster;
using namespace std::chrono_literals;

using amrvr::test::psnr_rgb;
using amrvr::test::reported_ms;

namespace {

// The CPU renderer on preset:small, one thread (a bit-exact oracle for any thread count anyway).
struct CpuBackend {
  std::mutex mutex;
  std::optional<amr::Hierarchy> h;
  std::map<int, spatial::KdTree> trees;
  std::atomic<int> renders{0};
  render::Image render(const render::Scene& scene) {
    std::lock_guard lock(mutex);
    if (!h) h = io::open_dataset("preset:small");
    const render::FrameDescription frame = render::frame_of(scene, *h);
    auto it = trees.find(frame.max_level);
    if (it == trees.end())
      it = trees.emplace(frame.max_level, spatial::KdTree::build(*h, frame.max_level)).first;
    render::CpuRenderOptions o;
    o.threads = 1;
    ++renders;
    return render::render_cpu(*h, it->second, frame, o).image;
  }
};

CpuBackend& backend() {
  static CpuBackend b;
  return b;
}

RemoteServerOptions quiet_server() {
  RemoteServerOptions o;
  o.log = [](std::string_view) {};
  return o;
}

RemoteRenderFn cpu_fn() {
  return image_renderer([](const render::Scene& s) { return backend().render(s); });
}

render::Scene scene(double azimuth = 0.0, int size = 48) {
  render::Scene s;
  s.dataset = "preset:small";
  s.frame.width = size;
  s.frame.height = size;
  s.renderer.name = amrvr::render::RendererKind::Cpu;
  render::Camera cam;
  cam.eye = {0.5 + 1.5 * std::cos(azimuth), 0.5 + 1.5 * std::sin(azimuth), 1.4};
  cam.center = {0.5, 0.5, 0.5};
  cam.up = {0, 0, 1};
  s.frame.camera = cam;
  render::TfSpec tf; // bright enough that most pixels carry colour
  tf.preset = "viridis";
  tf.opacity = 1.0;
  tf.range = std::array<double, 2>{1.0, 1.4};
  s.tf = tf;
  return s;
}

std::vector<std::uint8_t> oracle_rgba8(const render::Scene& s) {
  const render::Image img = backend().render(s);
  return render::to_display_rgba8(img, false, s.frame.background);
}

// The server on its own thread, polling until stopped.
struct ServerThread {
  zmq::context_t ctx;
  RemoteServer server;
  std::atomic<bool> stop{false};
  std::thread thread;
  explicit ServerThread(RemoteServerOptions o = quiet_server(), RemoteRenderFn fn = cpu_fn())
      : server(ctx, "tcp://127.0.0.1:*", std::move(fn), std::move(o)) {
    thread = std::thread([this] {
      while (!stop)
        (void)server.poll(20ms);
    });
  }
  ~ServerThread() { join(); }
  // Stops the thread; the server's stats may then be read race-free.
  void join() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

RemoteClientOptions client_options(std::chrono::milliseconds timeout = 10000ms) {
  RemoteClientOptions o;
  o.timeout = timeout;
  o.heartbeat = 100ms;
  return o;
}

// Polls until the frame answering `id` arrives (older frames are skipped) or `within` passes.
std::optional<RemoteFrame> frame_for(RemoteClient& c, std::uint64_t id,
                                     std::chrono::milliseconds within) {
  const auto end = Clock::now() + within;
  while (Clock::now() < end) {
    if (auto f = c.poll(50ms)) {
      if (f->request_id == id) return f;
      REQUIRE(f->request_id < id);
    }
  }
  return std::nullopt;
}

// A raw DEALER, for what RemoteClient never does (bursts, garbage, never reading).
struct RawViewer {
  zmq::context_t ctx;
  zmq::socket_t s{ctx, zmq::socket_type::dealer};
  explicit RawViewer(const std::string& endpoint, int rcvhwm = 1000) {
    s.set(zmq::sockopt::linger, 0);
    s.set(zmq::sockopt::rcvhwm, rcvhwm);
    s.connect(endpoint);
  }
  void send(const Frames& f) {
    for (std::size_t i = 0; i < f.size(); ++i)
      s.send(zmq::buffer(f[i]),
             i + 1 < f.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
  std::optional<remote::Message> recv(std::chrono::milliseconds within) {
    zmq_pollitem_t items[] = {{s.handle(), 0, ZMQ_POLLIN, 0}};
    if (zmq::poll(items, 1, within) <= 0) return std::nullopt;
    Frames parts;
    zmq::message_t m;
    do {
      (void)s.recv(m);
      parts.push_back(m.to_string());
    } while (m.more());
    return remote::decode(parts);
  }
};

remote::Request request_of(const render::Scene& s, std::uint64_t id, bool moving) {
  remote::Request r;
  r.request_id = id;
  r.width = static_cast<std::uint32_t>(s.frame.width);
  r.height = static_cast<std::uint32_t>(s.frame.height);
  r.moving = moving;
  r.scene = render::scene_to_json(s);
  return r;
}

} // namespace

TEST_CASE("remote: a CPU-rendering server answers a client, lossless at rest, JPEG while moving") {
  ServerThread st;
  RemoteClient client(st.server.endpoint(), client_options());
  const render::Scene s = scene(0.3);
  const std::vector<std::uint8_t> expected = oracle_rgba8(s);
  int lit = 0; // the frame shows something, so blank images cannot pass
  for (std::size_t p = 0; p < expected.size(); p += 4)
    lit += expected[p] + expected[p + 1] + expected[p + 2] > 30 ? 1 : 0;
  REQUIRE(lit > 200);

  const std::uint64_t rest = client.request(s, false);
  const auto still = frame_for(client, rest, 20s);
  REQUIRE(still);
  CHECK(still->encoding == remote::Encoding::Png);
  CHECK(still->width == 48);
  CHECK(still->height == 48);
  CHECK(still->rgba == expected); // lossless: bit for bit the display conversion of the render
  CHECK(still->render_seconds > 0.0);
  CHECK(still->round_trip_seconds >= still->render_seconds);

  const std::uint64_t moving = client.request(s, true);
  const auto lossy = frame_for(client, moving, 20s);
  REQUIRE(lossy);
  CHECK(lossy->encoding == remote::Encoding::Jpeg);
  const double psnr = psnr_rgb(lossy->rgba, expected);
  MESSAGE("moving frame: ", lossy->encoded_bytes, " JPEG bytes (quality 80) vs ",
          still->encoded_bytes, " PNG bytes; PSNR ", psnr, " dB");
  CHECK(psnr > 27.0); // quality 80, 48x48 with sharp blob edges (measured 30.1 dB)
  CHECK(psnr < 1e9);
  // The viewer's quality reaches the encoder.
  RemoteClientOptions hq = client_options();
  hq.jpeg_quality = 95;
  RemoteClient fine(st.server.endpoint(), hq);
  const auto better = frame_for(fine, fine.request(s, true), 20s);
  REQUIRE(better);
  MESSAGE("quality 95: ", better->encoded_bytes, " bytes, PSNR ", psnr_rgb(better->rgba, expected),
          " dB");
  CHECK(psnr_rgb(better->rgba, expected) > psnr + 3.0);
  CHECK(better->encoded_bytes > lossy->encoded_bytes);
  // The size in the request wins over the scene's, and other sizes work.
  const render::Scene wide = scene(0.3, 64);
  const auto f2 = frame_for(client, client.request(wide, false), 20s);
  REQUIRE(f2);
  CHECK(f2->width == 64);
  st.join();
  CHECK(st.server.stats().frames == 4);
}

TEST_CASE("remote: stale requests are dropped, the newest is answered") {
  SUBCASE("a burst of 20 queued requests renders once, the last") {
    zmq::context_t ctx;
    RemoteServer server(ctx, "tcp://127.0.0.1:*", cpu_fn(), quiet_server());
    RawViewer peer(server.endpoint());
    // Let the connection come up so the whole burst is queued at the server before it polls.
    peer.send(remote::encode(remote::Heartbeat{}));
    while (!peer.recv(10ms))
      (void)server.poll(10ms);
    for (std::uint64_t id = 1; id <= 20; ++id)
      peer.send(remote::encode(request_of(scene(0.1 * double(id)), id, true)));
    std::this_thread::sleep_for(200ms); // all 20 are queued now (loopback)
    const int before = backend().renders;
    CHECK(server.poll(0ms));
    CHECK_FALSE(server.poll(0ms)); // nothing left: the 19 older ones are gone, not queued
    CHECK(backend().renders - before == 1);
    CHECK(server.stats().superseded == 19);
    const auto reply = peer.recv(5s);
    REQUIRE(reply);
    const auto* f = std::get_if<remote::Frame>(&*reply);
    REQUIRE(f != nullptr);
    CHECK(f->request_id == 20);
    CHECK(f->superseded == 19);
    CHECK(f->encoding == remote::Encoding::Jpeg);
  }
  SUBCASE("20 fast RemoteClient requests: fewer renders, the last answered") {
    ServerThread st;
    RemoteClient client(st.server.endpoint(), client_options());
    const int before = backend().renders;
    std::uint64_t last = 0;
    for (int i = 0; i < 20; ++i) {
      last = client.request(scene(0.05 * i), true);
      (void)client.poll(2ms); // a render loop's quick look; frames that arrive are stale
    }
    const auto f = frame_for(client, last, 20s);
    REQUIRE(f);
    CHECK(f->request_id == last);
    const int renders = backend().renders - before;
    MESSAGE("20 requests: ", renders, " rendered, ", client.requests_sent(), " sent, ",
            client.requests_superseded(), " superseded in the client");
    CHECK(renders < 20);
    CHECK(client.requests_sent() + client.requests_superseded() == 20);
    CHECK_FALSE(client.busy());
  }
}

TEST_CASE("remote: a viewer that stops reading or vanishes never blocks the server") {
  ServerThread st;
  {
    RawViewer deaf(st.server.endpoint(), /*rcvhwm=*/1);
    for (std::uint64_t id = 1; id <= 30; ++id) {
      deaf.send(remote::encode(request_of(scene(0.2 * double(id), 32), id, false)));
      std::this_thread::sleep_for(5ms);
    }
    std::this_thread::sleep_for(300ms);
    // `deaf` goes away here without a BYE, with frames still addressed to it.
  }
  RawViewer ghost(st.server.endpoint());
  ghost.send(remote::encode(request_of(scene(1.0, 32), 1, true)));
  // ghost closes at once: its request may render into the void.
  RemoteClient client(st.server.endpoint(), client_options(5000ms));
  const auto f = frame_for(client, client.request(scene(0.7), false), 20s);
  REQUIRE(f);
  CHECK(f->rgba == oracle_rgba8(scene(0.7)));
}

TEST_CASE("remote: malformed messages and bad scenes get an ERROR and disturb nobody") {
  ServerThread st;
  RemoteClient client(st.server.endpoint(), client_options());
  RawViewer bad(st.server.endpoint());

  bad.send({"garbage"});
  auto reply = bad.recv(5s);
  REQUIRE(reply);
  REQUIRE(std::holds_alternative<remote::Error>(*reply));
  CHECK(std::get<remote::Error>(*reply).code == remote::ErrorCode::Malformed);

  Frames v2 = remote::encode(request_of(scene(), 1, true));
  v2[0][10] = 9;
  bad.send(v2);
  reply = bad.recv(5s);
  REQUIRE(reply);
  CHECK(std::get<remote::Error>(*reply).code == remote::ErrorCode::VersionMismatch);

  remote::Request broken = request_of(scene(), 2, true);
  broken.scene = R"({"format_version": 1, "dataset": "preset:small", "camera": {"eye": [1, 2]}})";
  bad.send(remote::encode(broken));
  reply = bad.recv(10s);
  REQUIRE(reply);
  const auto& e = std::get<remote::Error>(*reply);
  CHECK(e.code == remote::ErrorCode::BadRequest);
  CHECK(e.request_id == 2);
  CHECK(e.message.find("viewer request 2") != std::string::npos);

  // A TF file would make the server open a path the viewer names: refused.
  render::Scene with_file = scene();
  render::TfSpec tf;
  tf.file = "/etc/passwd";
  with_file.tf = tf;
  const std::uint64_t id = client.request(with_file, false);
  std::string message;
  const auto end = Clock::now() + 10s;
  while (message.empty() && Clock::now() < end) {
    try {
      (void)client.poll(50ms);
    } catch (const RemoteError& err) {
      message = err.what();
    }
  }
  CHECK(message.find("transfer_function.file") != std::string::npos);
  CHECK(message.find("viewer request " + std::to_string(id)) != std::string::npos);

  // The well-behaved viewer is still served.
  const auto f = frame_for(client, client.request(scene(0.4), false), 20s);
  REQUIRE(f);
  CHECK(f->rgba == oracle_rgba8(scene(0.4)));
  st.join();
  CHECK(st.server.stats().rejected >= 2);
  CHECK(st.server.stats().failed >= 2);
}

TEST_CASE("remote: a dead or absent server is a clear RemoteError, not a hang") {
  SUBCASE("nobody listening") {
    RemoteClient client("tcp://127.0.0.1:1", client_options(300ms));
    std::string message;
    const auto end = Clock::now() + 20s; // against a hang: a client that never gives up
    try {
      while (Clock::now() < end)
        (void)client.poll(50ms);
    } catch (const RemoteError& e) {
      message = e.what();
    }
    CAPTURE(message);
    CHECK(message.find("tcp://127.0.0.1:1") != std::string::npos);
    // It gave up on its timeout, not before, by its own measure.
    CHECK(reported_ms(message, "no answer from the server for ") >= 300ms);
  }
  SUBCASE("the server goes away mid-session") {
    auto st = std::make_unique<ServerThread>();
    RemoteClient client(st->server.endpoint(), client_options(500ms));
    REQUIRE(frame_for(client, client.request(scene(), false), 20s));
    st.reset();
    (void)client.request(scene(0.5), false);
    std::string message;
    const auto end = Clock::now() + 20s; // against a hang
    while (message.empty() && Clock::now() < end) {
      try {
        (void)client.poll(50ms);
      } catch (const RemoteError& e) {
        message = e.what();
      }
    }
    CAPTURE(message);
    CHECK(reported_ms(message, "no answer from the server for ") >= 500ms);
    CHECK_FALSE(client.busy()); // starts afresh: the next request() tries again
  }
}

TEST_CASE("remote: CURVE admits a viewer with an allowed key and refuses a stranger") {
  const KeyPair server = generate_keypair();
  const KeyPair viewer = generate_keypair();
  const KeyPair stranger = generate_keypair();
  zmq::context_t ctx;
  RemoteServerOptions o = quiet_server();
  o.curve = CurveSettings{server.public_key, server.secret_key, {}, {viewer.public_key}};
  RemoteServer rs(ctx, "tcp://127.0.0.1:*", cpu_fn(), o);
  auto serve_until = [&](RemoteClient& c, std::uint64_t id, std::chrono::milliseconds within) {
    const auto end = Clock::now() + within;
    while (Clock::now() < end) {
      (void)rs.poll(10ms);
      if (auto f = c.poll(10ms); f && f->request_id == id) return true;
    }
    return false;
  };
  RemoteClientOptions good = client_options(1500ms);
  good.curve = CurveSettings{viewer.public_key, viewer.secret_key, server.public_key, {}};
  RemoteClient friend_client(rs.endpoint(), good);
  CHECK(serve_until(friend_client, friend_client.request(scene(), false), 10s));

  RemoteClientOptions bad = client_options(800ms);
  bad.curve = CurveSettings{stranger.public_key, stranger.secret_key, server.public_key, {}};
  RemoteClient stranger_client(rs.endpoint(), bad);
  const std::uint64_t id = stranger_client.request(scene(), false);
  bool refused = false;
  try {
    refused = !serve_until(stranger_client, id, 3s);
  } catch (const RemoteError&) {
    refused = true;
  }
  CHECK(refused);
  CHECK(rs.stats().frames == 1);
}

TEST_CASE(
    "remote: a frame slower than the viewer's timeout keeps the viewer, which gets the frame") {
  // The render sleeps for several client timeouts. Only heartbeats answered by the server's
  // socket thread while the caller's thread renders keep the client from giving up.
  constexpr auto timeout = 400ms;
  std::atomic<int> slow_renders{0};
  ServerThread st(quiet_server(), image_renderer([&](const render::Scene& s) {
                    std::this_thread::sleep_for(4 * timeout);
                    ++slow_renders;
                    return backend().render(s);
                  }));
  RemoteClient client(st.server.endpoint(), client_options(timeout));
  const render::Scene s = scene();
  const std::uint64_t id = client.request(s, false);
  std::optional<RemoteFrame> f;
  CHECK_NOTHROW(f = frame_for(client, id, 30s));
  REQUIRE(f);
  CHECK(slow_renders == 1);
  CHECK(f->render_seconds >= 4 * std::chrono::duration<double>(timeout).count());
  CHECK(f->rgba == oracle_rgba8(s));
}

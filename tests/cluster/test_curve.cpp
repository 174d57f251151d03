// CURVE on the cluster transport: a coordinator with a key pair and an allow-list admits a node
// holding an allowed key and refuses one with another key or with no CURVE at all; without a list
// it admits nobody (fail closed) unless told to admit any key; the node and viewer sockets each
// check their own list (ZAP domains), and a domain nobody serves is refused; `amrvr coordinator`
// refuses CURVE without allow-lists; key files round-trip and malformed ones are named errors.
// No GPU needed.
#include "cluster/keys.hpp"
#include "cluster/remote_client.hpp"
#include "cluster/remote_server.hpp"
#include "cluster/transport.hpp"
#include "support/temp_dir.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <thread>

using namespace amrvr;
using namespace amrvr::cluster;
using namespace std::chrono_literals;

namespace {

TransportOptions quiet(std::optional<CurveSettings> curve = std::nullopt) {
  TransportOptions t;
  t.curve = std::move(curve);
  t.heartbeat.interval = 100ms;
  t.log = [](std::string_view) {};
  return t;
}

// Polls the coordinator (and the node, whose poll drives its sends) until a node joins or time's
// up.
bool joins(Coordinator& c, NodeConnection& n, std::chrono::milliseconds within) {
  const auto end = Clock::now() + within;
  while (Clock::now() < end) {
    (void)n.poll(10ms);
    for (const auto& e : c.poll(10ms))
      if (e.kind == CoordinatorEvent::Kind::Joined) return true;
  }
  return false;
}

CurveSettings pair_of(const KeyPair& own, const std::string& server_key = {}) {
  CurveSettings c;
  c.public_key = own.public_key;
  c.secret_key = own.secret_key;
  c.server_public_key = server_key;
  return c;
}

// A viewer socket whose frames are blank: what is tested here is who gets one.
RemoteRenderFn blank_frames() {
  return image_renderer([](const render::Scene& s) {
    render::Image img;
    img.width = s.frame.width;
    img.height = s.frame.height;
    img.rgba.assign(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 4,
                    0.0);
    return img;
  });
}

// True if a viewer with `keys` gets a frame from `rs` within `within`; a timeout (RemoteError) or
// no frame is a refusal.
bool viewer_served(RemoteServer& rs, const CurveSettings& keys, std::chrono::milliseconds within) {
  RemoteClientOptions o;
  o.curve = keys;
  o.timeout = within;
  o.heartbeat = 100ms;
  RemoteClient client(rs.endpoint(), o);
  render::Scene scene;
  scene.dataset = "preset:small";
  scene.frame.width = 8;
  scene.frame.height = 8;
  scene.renderer.name = amrvr::render::RendererKind::Cpu;
  const std::uint64_t id = client.request(scene, false);
  const auto end = Clock::now() + within;
  try {
    while (Clock::now() < end) {
      (void)rs.poll(10ms);
      if (auto f = client.poll(10ms); f && f->request_id == id) return true;
    }
  } catch (const RemoteError&) {
  }
  return false;
}

// A CURVE ROUTER bound in `ctx` with zap_domain `domain`: does a client holding `client` get a
// message through?
bool raw_server_admits(zmq::context_t& ctx, const KeyPair& server, const char* domain,
                       const KeyPair& client) {
  zmq::socket_t s(ctx, zmq::socket_type::router);
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::curve_server, true);
  s.set(zmq::sockopt::curve_publickey, server.public_key);
  s.set(zmq::sockopt::curve_secretkey, server.secret_key);
  s.set(zmq::sockopt::zap_domain, domain);
  s.bind("tcp://127.0.0.1:*");
  zmq::context_t client_ctx;
  zmq::socket_t d(client_ctx, zmq::socket_type::dealer);
  d.set(zmq::sockopt::linger, 0);
  set_curve_client(d, pair_of(client), server.public_key, "test client", "server key");
  d.connect(s.get(zmq::sockopt::last_endpoint));
  (void)d.send(zmq::str_buffer("hello"), zmq::send_flags::dontwait);
  zmq_pollitem_t items[] = {{s.handle(), 0, ZMQ_POLLIN, 0}};
  return zmq::poll(items, 1, 1500ms) > 0;
}

} // namespace

TEST_CASE("curve: only a node holding an allowed key gets in") {
  const KeyPair server = generate_keypair();
  const KeyPair allowed = generate_keypair();
  const KeyPair stranger = generate_keypair();
  zmq::context_t server_ctx, node_ctx;
  Coordinator c(
      server_ctx, "tcp://127.0.0.1:*",
      quiet(CurveSettings{server.public_key, server.secret_key, {}, {allowed.public_key}}));

  SUBCASE("a stranger's key is refused") {
    NodeConnection n(
        node_ctx, c.endpoint(), Hello{0, "stranger", "", ""},
        quiet(CurveSettings{stranger.public_key, stranger.secret_key, server.public_key, {}}));
    CHECK_FALSE(joins(c, n, 700ms));
    CHECK(c.live_nodes().empty());
  }
  SUBCASE("a plain client is refused") {
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "plain", "", ""}, quiet());
    CHECK_FALSE(joins(c, n, 700ms));
  }
  SUBCASE("a client with the wrong server key is refused") {
    NodeConnection n(
        node_ctx, c.endpoint(), Hello{0, "wrong-server", "", ""},
        quiet(CurveSettings{allowed.public_key, allowed.secret_key, stranger.public_key, {}}));
    CHECK_FALSE(joins(c, n, 700ms));
  }
  SUBCASE("the allowed key gets in") {
    NodeConnection n(
        node_ctx, c.endpoint(), Hello{0, "friend", "", ""},
        quiet(CurveSettings{allowed.public_key, allowed.secret_key, server.public_key, {}}));
    CHECK(joins(c, n, 3000ms));
    CHECK(c.live_nodes().size() == 1);
  }
}

TEST_CASE("curve: key files round-trip and malformed ones are named errors") {
  test::TempDir dir("amrvr-keys");
  const KeyPair kp = generate_keypair();
  write_keypair(dir / "node", kp);
  const KeyPair back = read_secret_key_file(dir / "node.key");
  CHECK(back.public_key == kp.public_key);
  CHECK(back.secret_key == kp.secret_key);
  CHECK(read_public_key_file(dir / "node.pub") == kp.public_key);
  CHECK(read_public_key_file(dir / "node.key") == kp.public_key);
  CHECK_THROWS_AS(write_keypair(dir / "node", kp), DataError); // never overwritten
  { std::ofstream(dir / "allow.txt") << "# nodes\n" << kp.public_key << "\n\nnot-a-key\n"; }
  CHECK_THROWS_WITH_AS(read_allowed_keys(dir / "allow.txt"), doctest::Contains("line 4"),
                       DataError);
  CHECK_THROWS_AS(read_secret_key_file(dir / "node.pub"), DataError);
}

TEST_CASE("curve: loopback endpoints") {
  CHECK(is_loopback("tcp://127.0.0.1:5555"));
  CHECK(is_loopback("tcp://localhost:5555"));
  CHECK(is_loopback("tcp://[::1]:5555"));
  CHECK(is_loopback("ipc:///tmp/amrvr.sock"));
  CHECK_FALSE(is_loopback("tcp://0.0.0.0:5555"));
  CHECK_FALSE(is_loopback("tcp://*:5555"));
  CHECK_FALSE(is_loopback("tcp://10.0.0.5:5555"));
  // Parsed, not matched by prefix (issue 16): names that merely start like loopback resolve
  // anywhere and need CURVE.
  CHECK(is_loopback("tcp://127.1.2.3:*"));
  CHECK(is_loopback("tcp://[::1]:*"));
  CHECK_FALSE(is_loopback("tcp://127.evil.example:5555"));
  CHECK_FALSE(is_loopback("tcp://127.0.0.1.evil.example:5555"));
  CHECK_FALSE(is_loopback("tcp://localhost.evil.example:5555"));
  CHECK_FALSE(is_loopback("tcp://localhostx:5555"));
  CHECK_FALSE(is_loopback("tcp://[::1]x:5555"));
  CHECK_FALSE(is_loopback("tcp://[::2]:5555"));
  CHECK_FALSE(is_loopback("tcp://127.0.0.1"));
  CHECK_FALSE(is_loopback("tcp://127.0.0.1:55a5"));
  CHECK_FALSE(is_loopback("tcp://eth0;127.0.0.1:5555"));
  CHECK_FALSE(is_loopback("tcp://128.0.0.1:5555"));
}

TEST_CASE("curve: amrvr node refuses plain TCP to a name that only looks like loopback") {
  std::string out;
  CHECK(amrvr::test::run_command(
            std::string(AMRVR_BINARY) + " node --connect tcp://127.evil.example:5555 2>&1", &out) ==
        1);
  CAPTURE(out);
  CHECK(out.find("error: --connect tcp://127.evil.example:5555: not a loopback endpoint") !=
        std::string::npos);
  CHECK(out.find("need CURVE") != std::string::npos);
}

TEST_CASE(
    "curve: a node's peer socket admits only the keys it was told, and plain peers not at all") {
  const KeyPair b_keys = generate_keypair();
  const KeyPair a_keys = generate_keypair();
  const KeyPair stranger_keys = generate_keypair();
  const auto curve = [](const KeyPair& k) {
    CurveSettings c;
    c.public_key = k.public_key;
    c.secret_key = k.secret_key;
    return c;
  };
  // One context each: every context has its own ZAP handler, as every node process does.
  zmq::context_t b_ctx, a_ctx, s_ctx, p_ctx;
  PeerLink b(b_ctx, "tcp://127.0.0.1:*", quiet(curve(b_keys)));
  PeerLink a(a_ctx, "tcp://127.0.0.1:*", quiet(curve(a_keys)));
  PeerLink stranger(s_ctx, "tcp://127.0.0.1:*", quiet(curve(stranger_keys)));
  PeerLink plain(p_ctx, "tcp://127.0.0.1:*", quiet());
  CHECK(b.public_key() == b_keys.public_key);
  b.allow({a_keys.public_key});
  const PeerAddress to_b{b.endpoint(), b_keys.public_key};
  const Piece piece{1, 0, 0, {0, 0, 1, 1}, PixelFormat::Rgba16F, std::string(8, '\1')};
  const Piece from_stranger{1, 0, 9, {0, 0, 1, 1}, PixelFormat::Rgba16F, std::string(8, '\2')};
  REQUIRE(stranger.send(to_b, from_stranger));
  REQUIRE(plain.send({b.endpoint(), ""}, from_stranger));
  REQUIRE(a.send(to_b, piece));
  const auto got = b.receive(Clock::now() + 2000ms);
  REQUIRE(got);
  CHECK(std::get<Piece>(*got) == piece);
  CHECK_FALSE(b.receive(Clock::now() + 500ms)); // the stranger's and the plain piece never came
  // A CURVE node cannot send to a peer without a key.
  CHECK_THROWS_AS((void)a.send({plain.endpoint(), ""}, piece), std::runtime_error);
}

TEST_CASE(
    "curve: fail closed: without an allow-list no node gets in, with allow_any_key any node") {
  const KeyPair server = generate_keypair();
  const KeyPair node = generate_keypair();
  zmq::context_t server_ctx, node_ctx;
  SUBCASE("an empty list admits nobody") {
    Coordinator c(server_ctx, "tcp://127.0.0.1:*", quiet(pair_of(server)));
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "someone", "", ""},
                     quiet(pair_of(node, server.public_key)));
    CHECK_FALSE(joins(c, n, 700ms));
  }
  SUBCASE("allow_any_key admits a key nobody listed") {
    CurveSettings any = pair_of(server);
    any.allow_any_key = true;
    Coordinator c(server_ctx, "tcp://127.0.0.1:*", quiet(any));
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "someone", "", ""},
                     quiet(pair_of(node, server.public_key)));
    CHECK(joins(c, n, 3000ms));
  }
}

TEST_CASE("curve: each socket checks its own list: a viewer's key cannot join as a node, nor a "
          "node's as a viewer") {
  const KeyPair server = generate_keypair();
  const KeyPair node = generate_keypair();
  const KeyPair viewer = generate_keypair();
  // One context, as in `amrvr coordinator --serve`: one ZAP handler answers for both sockets.
  zmq::context_t ctx, node_ctx;
  CurveSettings nodes = pair_of(server);
  nodes.allowed_clients = {node.public_key};
  CurveSettings viewers = pair_of(server);
  viewers.allowed_clients = {viewer.public_key};
  Coordinator c(ctx, "tcp://127.0.0.1:*", quiet(nodes));
  RemoteServerOptions ro;
  ro.curve = viewers;
  ro.log = [](std::string_view) {};
  RemoteServer rs(ctx, "tcp://127.0.0.1:*", blank_frames(), ro);

  SUBCASE("a viewer's key is refused on the node socket") {
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "viewer-as-node", "", ""},
                     quiet(pair_of(viewer, server.public_key)));
    CHECK_FALSE(joins(c, n, 700ms));
    CHECK(c.live_nodes().empty());
  }
  SUBCASE("a node's key is refused on the viewer socket") {
    CHECK_FALSE(viewer_served(rs, pair_of(node, server.public_key), 800ms));
    CHECK(rs.stats().frames == 0);
  }
  SUBCASE("each key is admitted where it is listed") {
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "node", "", ""},
                     quiet(pair_of(node, server.public_key)));
    CHECK(joins(c, n, 3000ms));
    CHECK(viewer_served(rs, pair_of(viewer, server.public_key), 5000ms));
  }
}

TEST_CASE("curve: the ZAP handler refuses a CURVE socket whose domain nobody serves") {
  const KeyPair server = generate_keypair();
  const KeyPair node = generate_keypair();
  zmq::context_t ctx;
  CurveSettings nodes = pair_of(server);
  nodes.allowed_clients = {node.public_key};
  const Coordinator c(ctx, "tcp://127.0.0.1:*", quiet(nodes));
  CHECK(raw_server_admits(ctx, server, kZapNodes, node)); // the control: the served domain
  CHECK_FALSE(raw_server_admits(ctx, server, "some-other-domain", node));
  // One socket per domain and context: a second would share the first one's list unawares.
  CHECK_THROWS_WITH_AS(Coordinator(ctx, "tcp://127.0.0.1:*", quiet(nodes)),
                       doctest::Contains("already served"), std::runtime_error);
}

TEST_CASE(
    "curve: amrvr coordinator fails closed without allow-lists and warns on --allow-any-key") {
  test::TempDir dir("amrvr-fail-closed");
  write_keypair(dir / "coord", generate_keypair());
  write_keypair(dir / "node", generate_keypair());
  std::filesystem::copy_file(dir / "node.pub", dir / "nodes.txt");
  { std::ofstream(dir / "empty.txt") << "# nobody yet\n"; }
  const std::string coordinator =
      std::string(AMRVR_BINARY) + " coordinator preset:small --nodes 1 --wait 0.2 --listen ipc://" +
      (dir / "n").string() + " --curve-key " + (dir / "coord.key").string();
  const auto run = [](const std::string& cmd, std::string& out) {
    return amrvr::test::run_command(cmd + " 2>&1", &out);
  };
  std::string out;
  SUBCASE("--curve-key without --allow-nodes") {
    CHECK(run(coordinator, out) == 1);
    CAPTURE(out);
    CHECK(out.find("a CURVE socket needs an allow-list: --allow-nodes FILE") != std::string::npos);
    CHECK(out.find("--allow-any-key") != std::string::npos);
  }
  SUBCASE("--serve without --allow-viewers") {
    CHECK(run(coordinator + " --allow-nodes " + (dir / "nodes.txt").string() + " --serve ipc://" +
                  (dir / "v").string(),
              out) == 1);
    CAPTURE(out);
    CHECK(out.find("--serve ipc://") != std::string::npos);
    CHECK(out.find("--allow-viewers FILE") != std::string::npos);
  }
  SUBCASE("an allow-list without keys") {
    CHECK(run(coordinator + " --allow-nodes " + (dir / "empty.txt").string(), out) == 1);
    CAPTURE(out);
    CHECK(out.find((dir / "empty.txt").string() + ": no keys") != std::string::npos);
  }
  SUBCASE("--allow-viewers without --serve") {
    CHECK(run(coordinator + " --allow-nodes " + (dir / "nodes.txt").string() + " --allow-viewers " +
                  (dir / "nodes.txt").string(),
              out) == 1);
    CAPTURE(out);
    CHECK(out.find("--allow-viewers needs --serve") != std::string::npos);
  }
  SUBCASE("--allow-any-key is explicit and warns") {
    CHECK(run(coordinator + " --allow-any-key", out) == 1); // no node comes within --wait
    CAPTURE(out);
    CHECK(out.find("warning: --allow-any-key: --listen ipc://") != std::string::npos);
    CHECK(out.find("only 0 of 1 nodes joined") != std::string::npos);
  }
  SUBCASE("the deprecated --allow fills both lists and warns") {
    CHECK(run(coordinator + " --allow " + (dir / "nodes.txt").string(), out) == 1);
    CAPTURE(out);
    CHECK(out.find("warning: --allow is deprecated") != std::string::npos);
    CHECK(out.find("only 0 of 1 nodes joined") != std::string::npos);
  }
}

// CURVE on the cluster transport: a coordinator with a key pair and an allow-list admits a node
// holding an allowed key and refuses one with another key or with no CURVE at all; key files
// round-trip and malformed ones are named errors. No GPU needed.
#include "cluster/keys.hpp"
#include "cluster/transport.hpp"
#include "support/temp_dir.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <fstream>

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

// Polls the coordinator (and the node, whose poll drives its sends) until a node joins or time's up.
bool joins(Coordinator& c, NodeConnection& n, std::chrono::milliseconds within) {
  const auto end = Clock::now() + within;
  while (Clock::now() < end) {
    (void)n.poll(10ms);
    for (const auto& e : c.poll(10ms))
      if (e.kind == CoordinatorEvent::Kind::Joined) return true;
  }
  return false;
}

} // namespace

TEST_CASE("curve: only a node holding an allowed key gets in") {
  const KeyPair server = generate_keypair();
  const KeyPair allowed = generate_keypair();
  const KeyPair stranger = generate_keypair();
  zmq::context_t server_ctx, node_ctx;
  Coordinator c(server_ctx, "tcp://127.0.0.1:*",
                quiet(CurveSettings{server.public_key, server.secret_key, {}, {allowed.public_key}}));

  SUBCASE("a stranger's key is refused") {
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "stranger", "", ""},
                     quiet(CurveSettings{stranger.public_key, stranger.secret_key, server.public_key, {}}));
    CHECK_FALSE(joins(c, n, 700ms));
    CHECK(c.live_nodes().empty());
  }
  SUBCASE("a plain client is refused") {
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "plain", "", ""}, quiet());
    CHECK_FALSE(joins(c, n, 700ms));
  }
  SUBCASE("a client with the wrong server key is refused") {
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "wrong-server", "", ""},
                     quiet(CurveSettings{allowed.public_key, allowed.secret_key, stranger.public_key, {}}));
    CHECK_FALSE(joins(c, n, 700ms));
  }
  SUBCASE("the allowed key gets in") {
    NodeConnection n(node_ctx, c.endpoint(), Hello{0, "friend", "", ""},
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
  {
    std::ofstream(dir / "allow.txt") << "# nodes\n" << kp.public_key << "\n\nnot-a-key\n";
  }
  CHECK_THROWS_WITH_AS(read_allowed_keys(dir / "allow.txt"), doctest::Contains("line 4"), DataError);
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
  CHECK(amrvr::test::run_command(std::string(AMRVR_BINARY) + " node --connect tcp://127.evil.example:5555 2>&1", &out) ==
        1);
  CAPTURE(out);
  CHECK(out.find("error: --connect tcp://127.evil.example:5555: not a loopback endpoint") != std::string::npos);
  CHECK(out.find("need CURVE") != std::string::npos);
}

TEST_CASE("curve: a node's peer socket admits only the keys it was told, and plain peers not at all") {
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

// A node that reconnects (new ZeroMQ identity, same name) replaces its old entry at once, so no
// zombie entry takes work; the old identity is reported as Left.
#include "cluster/transport.hpp"

#include <doctest/doctest.h>

using namespace amrvr::cluster;
using namespace std::chrono_literals;

TEST_CASE("transport: a node reconnecting under the same name replaces its old entry") {
  // Nothing here polls the node connections, so they never heartbeat: an expiry (30 s) longer
  // than any wait below keeps every entry live, and only the replacement can remove one.
  TransportOptions t;
  t.heartbeat.interval = 100ms;
  t.heartbeat.liveness = 300;
  t.log = [](std::string_view) {};
  zmq::context_t ctx;
  Coordinator c(ctx, "tcp://127.0.0.1:*", t);
  const auto wait_for = [&](CoordinatorEvent::Kind kind, std::vector<CoordinatorEvent>& seen) {
    const auto end = Clock::now() + 10s; // against a hang
    while (Clock::now() < end)
      for (auto& e : c.poll(20ms)) {
        seen.push_back(e);
        if (e.kind == kind) return true;
      }
    return false;
  };
  std::vector<CoordinatorEvent> seen;
  NodeConnection first(ctx, c.endpoint(), Hello{0, "host:42", "", ""}, t);
  NodeConnection other(ctx, c.endpoint(), Hello{1, "host:43", "", ""}, t);
  while (c.live_nodes().size() < 2)
    REQUIRE(wait_for(CoordinatorEvent::Kind::Joined, seen));
  const auto ids = c.live_nodes();
  const NodeId first_id = c.find(ids[0])->hello.name == "host:42" ? ids[0] : ids[1];

  NodeConnection again(ctx, c.endpoint(), Hello{0, "host:42", "", ""}, t); // as after a reconnect
  seen.clear();
  REQUIRE(wait_for(CoordinatorEvent::Kind::Left, seen));
  CHECK(seen.back().node == first_id);
  CHECK(c.find(first_id) == nullptr);
  CHECK(c.live_nodes().size() == 2);
  int named = 0;
  for (const auto& id : c.live_nodes())
    named += c.find(id)->hello.name == "host:42" ? 1 : 0;
  CHECK(named == 1);
}

// The ZeroMQ transport on loopback: heartbeats keep nodes alive, silent nodes are declared dead
// by their heartbeat expiry, bad messages get ERROR replies while good nodes keep working.
// Intervals are short (100 ms, expiry 400 ms) so each case takes well under a few seconds, yet
// long enough that a loaded 2-core CI machine running other tests beside these does not starve a
// heartbeat thread. How soon after the expiry a death is noticed is a matter of load, so the
// tests bound it only from below; `amrvr bench cluster` measures it.
#include "cluster/transport.hpp"
#include "reported_ms.hpp"

#include <doctest/doctest.h>

#include <atomic>
#include <mutex>
#include <thread>

using namespace amrvr::cluster;
using namespace std::chrono_literals;
using amrvr::test::reported_ms;

namespace {

TransportOptions fast(std::vector<std::string>* log = nullptr) {
  TransportOptions o;
  o.heartbeat.interval = 100ms;
  o.heartbeat.liveness = 4;
  if (log != nullptr)
    o.log = [log](std::string_view line) { log->emplace_back(line); };
  else
    o.log = [](std::string_view) {};
  return o;
}

enum class Ending { Bye, Close, Freeze };

// A render node in its own thread: answers WORK with a RESULT of the same frame id, until told to
// stop; then says BYE, vanishes without a word (a killed process), or freezes (a hung one).
class FakeNode {
public:
  FakeNode(zmq::context_t& ctx, const std::string& endpoint, std::string name, Ending ending,
           TransportOptions options = fast())
      : thread_([this, &ctx, endpoint, name, ending, options] {
          NodeConnection node(ctx, endpoint, Hello{0, name, "", ""}, options);
          while (!stop_) {
            if (auto m = node.poll(10ms)) {
              if (const auto* w = std::get_if<Work>(&*m)) {
                Result r;
                r.frame_id = w->frame_id;
                node.send(r);
              }
            }
          }
          stopped_at_ = Clock::now().time_since_epoch().count();
          if (ending == Ending::Bye) node.close();
          if (ending == Ending::Freeze) {
            while (!unfreeze_)
              std::this_thread::sleep_for(5ms);
            (void)node.poll(500ms); // resume: heartbeats and HELLO flow again
            while (!finish_)
              (void)node.poll(10ms);
          }
          reconnects_ = node.reconnects();
        }) {}
  ~FakeNode() {
    stop_ = unfreeze_ = finish_ = true;
    thread_.join();
  }
  void stop() {
    stop_ = true;
    while (stopped_at_ == 0)
      std::this_thread::sleep_for(1ms);
  }
  void unfreeze() { unfreeze_ = true; }
  [[nodiscard]] Clock::time_point stopped_at() const {
    return Clock::time_point(Clock::duration(stopped_at_.load()));
  }

private:
  std::atomic<bool> stop_{false}, unfreeze_{false}, finish_{false};
  std::atomic<Clock::rep> stopped_at_{0};
  std::atomic<int> reconnects_{0};
  std::thread thread_;
};

int count(const std::vector<CoordinatorEvent>& events, CoordinatorEvent::Kind kind);

const CoordinatorEvent& first(const std::vector<CoordinatorEvent>& events,
                              CoordinatorEvent::Kind kind) {
  const auto it =
      std::find_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; });
  REQUIRE(it != events.end());
  return *it;
}

// Polls until `n` events of `kind` arrived or `limit` passed; returns every event seen.
std::vector<CoordinatorEvent> poll_until(Coordinator& c, CoordinatorEvent::Kind kind,
                                         std::chrono::milliseconds limit, int n = 1) {
  std::vector<CoordinatorEvent> seen;
  const auto end = Clock::now() + limit;
  while (Clock::now() < end && count(seen, kind) < n) {
    for (auto& e :
         c.poll(std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now())))
      seen.push_back(std::move(e));
  }
  return seen;
}

int count(const std::vector<CoordinatorEvent>& events, CoordinatorEvent::Kind kind) {
  return static_cast<int>(
      std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; }));
}

// A raw DEALER for sending arbitrary bytes at the coordinator.
struct RawPeer {
  zmq::socket_t socket;
  RawPeer(zmq::context_t& ctx, const std::string& endpoint)
      : socket(ctx, zmq::socket_type::dealer) {
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(endpoint);
  }
  void send(const Frames& frames) {
    for (std::size_t i = 0; i < frames.size(); ++i)
      (void)socket.send(zmq::buffer(frames[i]),
                        i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
  // Pumps the coordinator while waiting for a reply.
  std::optional<Frames> reply(Coordinator& c, std::chrono::milliseconds limit) {
    const auto end = Clock::now() + limit;
    while (Clock::now() < end) {
      (void)c.poll(10ms);
      zmq::message_t msg;
      if (socket.recv(msg, zmq::recv_flags::dontwait)) {
        Frames f{msg.to_string()};
        while (msg.more() && socket.recv(msg, zmq::recv_flags::none))
          f.push_back(msg.to_string());
        return f;
      }
    }
    return std::nullopt;
  }
};

} // namespace

TEST_CASE("transport: binds loopback on a free port and reads the endpoint back") {
  zmq::context_t ctx;
  Coordinator a(ctx, "tcp://127.0.0.1:*", fast());
  Coordinator b(ctx, "tcp://127.0.0.1:*", fast());
  CHECK(a.endpoint().rfind("tcp://127.0.0.1:", 0) == 0);
  CHECK(a.endpoint().find('*') == std::string::npos);
  CHECK(a.endpoint() != b.endpoint());
  CHECK_THROWS_AS(Coordinator(ctx, a.endpoint(), fast()), std::runtime_error); // port taken
}

TEST_CASE("transport: heartbeats keep an idle node alive") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast());
  FakeNode node(ctx, coord.endpoint(), "idle", Ending::Bye);
  auto events = poll_until(coord, CoordinatorEvent::Kind::Joined, 10s);
  REQUIRE(count(events, CoordinatorEvent::Kind::Joined) == 1);
  CHECK(std::get<Hello>(*first(events, CoordinatorEvent::Kind::Joined).message).name == "idle");
  // Fifteen heartbeat intervals, nearly four expiry periods, with no work at all.
  events = poll_until(coord, CoordinatorEvent::Kind::Died, 1500ms);
  CHECK(count(events, CoordinatorEvent::Kind::Died) == 0);
  CHECK(coord.live_nodes().size() == 1);
}

TEST_CASE("transport: a node that stops heartbeating is declared dead by its heartbeat expiry") {
  for (const Ending ending : {Ending::Close, Ending::Freeze}) {
    CAPTURE(static_cast<int>(ending));
    zmq::context_t ctx;
    std::vector<std::string> log;
    Coordinator coord(ctx, "tcp://127.0.0.1:*", fast(&log));
    FakeNode keeper(ctx, coord.endpoint(), "keeper", Ending::Bye);
    FakeNode victim(ctx, coord.endpoint(), "victim", ending);
    auto events = poll_until(coord, CoordinatorEvent::Kind::Joined, 10s, 2);
    REQUIRE(coord.live_nodes().size() == 2);
    (void)poll_until(coord, CoordinatorEvent::Kind::Died, 300ms); // some heartbeats first
    victim.stop();
    // 10 s only against a hang: an expiry that never fires.
    events = poll_until(coord, CoordinatorEvent::Kind::Died, 10s);
    const auto noticed = Clock::now();
    REQUIRE(count(events, CoordinatorEvent::Kind::Died) == 1);
    CHECK(count(events, CoordinatorEvent::Kind::Left) == 0);
    const CoordinatorEvent& died = first(events, CoordinatorEvent::Kind::Died);
    // The timers declared it, after a whole expiry of silence as the coordinator measured it.
    CAPTURE(died.detail);
    CHECK(died.detail.rfind("node victim (", 0) == 0);
    CHECK(died.detail.ends_with(" ms: declared dead"));
    CHECK(reported_ms(died.detail, ") silent for ") >= fast().heartbeat.expiry());
    const auto after =
        std::chrono::duration_cast<std::chrono::milliseconds>(noticed - victim.stopped_at());
    CAPTURE(after.count());
    CHECK(after >= 300ms); // expiry (400 ms) minus at most one interval since its last heartbeat
    REQUIRE(coord.live_nodes().size() == 1);
    CHECK(coord.find(coord.live_nodes()[0])->hello.name == "keeper");
    CHECK(!log.empty());
  }
}

TEST_CASE("transport: with default settings a silent node is declared dead after 3 s of silence") {
  zmq::context_t ctx;
  TransportOptions defaults;
  defaults.log = [](std::string_view) {};
  CHECK(defaults.heartbeat.expiry() == 3000ms); // the README's "1 s interval, liveness 3"
  Coordinator coord(ctx, "tcp://127.0.0.1:*", defaults);
  FakeNode victim(ctx, coord.endpoint(), "victim", Ending::Close, defaults);
  REQUIRE(count(poll_until(coord, CoordinatorEvent::Kind::Joined, 10s),
                CoordinatorEvent::Kind::Joined) == 1);
  victim.stop();
  const auto events = poll_until(coord, CoordinatorEvent::Kind::Died, 20s); // against a hang
  const auto after = Clock::now() - victim.stopped_at();
  REQUIRE(count(events, CoordinatorEvent::Kind::Died) == 1);
  const CoordinatorEvent& died = first(events, CoordinatorEvent::Kind::Died);
  CAPTURE(died.detail);
  CHECK(died.detail.ends_with(" ms: declared dead"));
  CHECK(reported_ms(died.detail, ") silent for ") >= 3000ms);
  CHECK(after >= 1900ms); // not before two intervals of silence
}

TEST_CASE("transport: BYE removes a node at once") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast());
  FakeNode node(ctx, coord.endpoint(), "polite", Ending::Bye);
  REQUIRE(count(poll_until(coord, CoordinatorEvent::Kind::Joined, 10s),
                CoordinatorEvent::Kind::Joined) == 1);
  node.stop();
  const auto events = poll_until(coord, CoordinatorEvent::Kind::Left, 10s);
  CHECK(count(events, CoordinatorEvent::Kind::Left) == 1);
  CHECK(count(events, CoordinatorEvent::Kind::Died) == 0);
  CHECK(coord.live_nodes().empty());
}

TEST_CASE("transport: malformed and wrong-version messages get ERROR and the rest carries on") {
  zmq::context_t ctx;
  std::vector<std::string> log;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast(&log));
  FakeNode good(ctx, coord.endpoint(), "good", Ending::Bye);
  REQUIRE(count(poll_until(coord, CoordinatorEvent::Kind::Joined, 10s),
                CoordinatorEvent::Kind::Joined) == 1);
  RawPeer raw(ctx, coord.endpoint());

  raw.send({"hello", "world"});
  auto reply = raw.reply(coord, 10s);
  REQUIRE(reply);
  auto err = std::get<Error>(decode(*reply));
  CHECK(err.code == ErrorCode::Malformed);
  CHECK(err.message.find("expected 4 frames") != std::string::npos);

  Frames v4 = encode(Hello{0, "future", "", ""});
  v4[0][5] = 4;
  raw.send(v4);
  reply = raw.reply(coord, 10s);
  REQUIRE(reply);
  err = std::get<Error>(decode(*reply));
  CHECK(err.code == ErrorCode::VersionMismatch);
  CHECK(err.message == "protocol version 4, expected 3");

  Frames short_header = encode(Work{1, 0, {1, 2}, "", std::nullopt});
  short_header[2].resize(3);
  raw.send(short_header);
  reply = raw.reply(coord, 10s);
  REQUIRE(reply);
  CHECK(std::get<Error>(decode(*reply)).message.find("WORK header") != std::string::npos);

  raw.send(encode(Heartbeat{})); // valid, but never said HELLO
  reply = raw.reply(coord, 10s);
  REQUIRE(reply);
  CHECK(std::get<Error>(decode(*reply)).code == ErrorCode::NotRegistered);

  Frames bad_error = encode(Error{ErrorCode::Internal, 0, "x"});
  bad_error[2].clear();
  raw.send(bad_error); // an undecodable ERROR is logged, never answered (no ERROR ping-pong)
  CHECK(!raw.reply(coord, 300ms));

  // The good node noticed nothing: it is alive and still does its work.
  CHECK(coord.live_nodes().size() == 1);
  coord.send(coord.live_nodes()[0], Work{7, 0, {0, 1}, "camera", std::nullopt});
  const auto events = poll_until(coord, CoordinatorEvent::Kind::Received, 10s);
  REQUIRE(count(events, CoordinatorEvent::Kind::Received) == 1);
  CHECK(std::get<Result>(*first(events, CoordinatorEvent::Kind::Received).message).frame_id == 7);
  CHECK(count(events, CoordinatorEvent::Kind::Died) == 0);
  CHECK(std::count_if(log.begin(), log.end(), [](const std::string& l) {
          return l.find("rejected") != std::string::npos;
        }) == 4);
}

TEST_CASE("transport: a node declared dead comes back with a new HELLO") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast());
  FakeNode node(ctx, coord.endpoint(), "sleepy", Ending::Freeze, fast());
  REQUIRE(count(poll_until(coord, CoordinatorEvent::Kind::Joined, 10s),
                CoordinatorEvent::Kind::Joined) == 1);
  node.stop();
  REQUIRE(count(poll_until(coord, CoordinatorEvent::Kind::Died, 10s),
                CoordinatorEvent::Kind::Died) == 1);
  node.unfreeze();
  const auto events = poll_until(coord, CoordinatorEvent::Kind::Joined, 10s);
  REQUIRE(count(events, CoordinatorEvent::Kind::Joined) == 1);
  CHECK(std::get<Hello>(*first(events, CoordinatorEvent::Kind::Joined).message).name == "sleepy");
  CHECK(coord.live_nodes().size() == 1);
}

TEST_CASE("transport: a node notices a vanished coordinator and reconnects") {
  zmq::context_t ctx;
  std::optional<Coordinator> coord(std::in_place, ctx, "tcp://127.0.0.1:*", fast());
  NodeConnection node(ctx, coord->endpoint(), Hello{1, "n", "", ""}, fast());
  for (int i = 0; i < 10; ++i) {
    (void)coord->poll(10ms);
    (void)node.poll(10ms);
  }
  CHECK(node.coordinator_alive());
  CHECK(node.reconnects() == 0);
  coord.reset();
  (void)node.poll(1000ms); // more than the 400 ms expiry
  CHECK(node.reconnects() >= 1);
}

#pragma once
// ZeroMQ transport of the cluster protocol (zguide ch. 4, "Paranoid Pirate"): one ROUTER socket at
// the coordinator, one DEALER per render node. Both sides send HEARTBEAT every interval and count
// any message as a sign of life; a peer silent for `liveness` intervals is dead. Every wait has a
// deadline; a malformed or wrong-version message is answered with ERROR, logged, and otherwise
// ignored, so one bad peer disturbs nobody else.
#include "cluster/protocol.hpp"

#include <zmq.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace amrvr::cluster {

// One whole multipart ZeroMQ message, without blocking; false when none is queued. Parts beyond
// 8 (routing id + 4 frames + slack) are drained and dropped, so a flood of parts cannot exhaust
// memory; decoding then reports the wrong frame count. Shared by every amrvr socket.
bool recv_parts(zmq::socket_t& s, std::vector<std::string>& parts);

using Clock = std::chrono::steady_clock;

struct HeartbeatSettings {
  std::chrono::milliseconds interval{1000};
  int liveness = 3; // silent intervals before a peer is declared dead: 3 s by default
  [[nodiscard]] std::chrono::milliseconds expiry() const { return interval * liveness; }
};

// ZeroMQ CURVE (encryption and authentication; keys as 40-character Z85 text, see keys.hpp).
struct CurveSettings {
  std::string public_key; // this side's key pair
  std::string secret_key;
  std::string server_public_key; // node side: the coordinator's public key
  // Server side: the client public keys this socket lets in. The ZAP handler checks every
  // handshake against the list of the socket's own ZAP domain (kZapNodes, kZapViewers), so a key
  // let in on one socket is refused on another. Fails closed: an empty list admits nobody unless
  // allow_any_key, which the commands set only on an explicit --allow-any-key.
  std::vector<std::string> allowed_clients;
  bool allow_any_key = false;
};

// The ZAP domain of each kind of CURVE server socket, one list each.
inline constexpr const char* kZapNodes = "amrvr-nodes";     // the coordinator's node socket
inline constexpr const char* kZapViewers = "amrvr-viewers"; // the coordinator's --serve socket
inline constexpr const char* kZapPeers = "amrvr-peers";     // a node's peer socket

// ZAP (ZeroMQ RFC 27): libzmq asks inproc://zeromq.zap.01 of the socket's context about every
// CURVE handshake, so there is one handler per context, shared by every CURVE server socket in
// it; each socket registers its own domain and list. The reply admits a CURVE client only if its
// key is on the list of the domain its socket names: a domain nobody registered, another
// mechanism or an empty list (without allow_any_key) is refused before any message of the client
// reaches the socket. Thread-safe; answers on its own thread.
class ZapHandler {
public:
  using LogFn = std::function<void(const std::string&)>;
  ~ZapHandler();
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;

private:
  friend class ZapDomain; // the only way in: one registration per socket
  struct Domain {
    std::vector<std::string> keys; // 32-byte binary keys
    bool any_key = false;
    LogFn log;
  };
  // The handler of `ctx`, started on first use; it stops when the last holder lets go.
  [[nodiscard]] static std::shared_ptr<ZapHandler> of(zmq::context_t& ctx);
  explicit ZapHandler(zmq::context_t& ctx);
  // Starts answering for `domain` with these keys (checked to be Z85); refusals go to `log`.
  // Throws if the domain is already served in this context (one socket per domain).
  void serve(const std::string& domain, const CurveSettings& settings, LogFn log);
  void allow(const std::string& domain, const std::vector<std::string>& keys); // keys accumulate
  void forget(const std::string& domain); // its clients are refused from now on
  void run();
  [[nodiscard]] bool admits(const std::string& domain, const std::string& key, LogFn& log);

  zmq::socket_t socket_;
  std::mutex mutex_;
  std::map<std::string, Domain> domains_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// One CURVE server socket's registration with its context's ZapHandler: serves `domain` from
// construction and forgets it on destruction. Declare it before the socket it guards, so the
// socket closes first (also when a constructor throws after it).
class ZapDomain {
public:
  ZapDomain(zmq::context_t& ctx, std::string domain, const CurveSettings& settings,
            ZapHandler::LogFn log);
  ~ZapDomain();
  ZapDomain(const ZapDomain&) = delete;
  ZapDomain& operator=(const ZapDomain&) = delete;
  // Adds keys to this domain's list (keys accumulate).
  void allow(const std::vector<std::string>& keys) { handler_->allow(domain_, keys); }

private:
  std::shared_ptr<ZapHandler> handler_;
  std::string domain_;
};

// The client side of a CURVE connection: `own` key pair and the server's public key, each
// checked to be 40-character Z85 first (errors name "<who> public key", "<who> secret key" and
// `server_what`). Shared by the node's coordinator socket, its peer sockets and the remote viewer.
void set_curve_client(zmq::socket_t& s, const CurveSettings& own, const std::string& server_key,
                      const char* who, const char* server_what);

struct TransportOptions {
  std::optional<CurveSettings> curve; // none: plain TCP (loopback only, see is_loopback)
  HeartbeatSettings heartbeat;
  Limits limits;
  std::int64_t max_frame_bytes = std::int64_t{512} << 20; // ZMQ_MAXMSGSIZE: larger peers are cut
  // Where log lines go (malformed messages, deaths); stderr when empty.
  std::function<void(std::string_view)> log;
};

// A node as the coordinator's ROUTER sees it: its routing id (opaque bytes).
using NodeId = std::string;
[[nodiscard]] std::string printable(const NodeId& id); // hex, for logs

struct NodeInfo {
  NodeId id;
  Hello hello;
  Clock::time_point last_seen;
};

struct CoordinatorEvent {
  enum class Kind {
    Joined,   // HELLO from a new (or re-connecting) node; message holds the Hello
    Received, // an application message (RESULT, ERROR, ...) from a live node
    Died,     // silent for the expiry time: the node is forgotten
    Left,     // BYE: the node is forgotten
    Rejected, // a malformed, wrong-version or unregistered message, answered with ERROR
  };
  Kind kind = Kind::Received;
  NodeId node;
  std::optional<Message> message;
  std::string detail;
};

// True for endpoints only this machine can reach: ipc://, inproc://, tcp:// with a numeric IPv4
// address in 127.0.0.0/8, [::1], or the name localhost exactly, then :PORT or :*. Plain
// (non-CURVE) sockets anywhere else are refused by the commands.
[[nodiscard]] bool is_loopback(const std::string& endpoint);

class Coordinator {
public:
  // Binds `endpoint` (loopback with a free port by default) and reads back the bound endpoint.
  Coordinator(zmq::context_t& ctx, const std::string& endpoint = "tcp://127.0.0.1:*",
              TransportOptions options = {});
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;
  [[nodiscard]] const std::string& endpoint() const { return endpoint_; }

  // Waits at most `timeout` for traffic; meanwhile answers heartbeats and bad messages, sends
  // heartbeats when due and expires silent nodes. Returns as soon as something happened.
  std::vector<CoordinatorEvent> poll(std::chrono::milliseconds timeout);
  // To a node that is gone the message is silently dropped (ROUTER semantics): the heartbeat
  // expiry is what notices its absence.
  void send(const NodeId& node, const Message& m);

  [[nodiscard]] std::vector<NodeId> live_nodes() const; // in join order
  [[nodiscard]] const NodeInfo* find(const NodeId& node) const;

private:
  void handle(std::vector<std::string> parts, std::vector<CoordinatorEvent>& events);
  void reject(const NodeId& node, const Error& reply, std::vector<CoordinatorEvent>& events);
  void timers(std::vector<CoordinatorEvent>& events);
  void log(const std::string& line) const;

  TransportOptions options_;
  std::optional<ZapDomain> zap_; // before socket_: outlives it
  zmq::socket_t socket_;
  std::string endpoint_;
  std::vector<NodeInfo> nodes_;
  Clock::time_point next_heartbeat_;
};

// A node's peer socket for compositing between nodes: a PULL socket this node binds (its
// endpoint goes to the coordinator in HELLO and to the other nodes in each WORK's plan), and one
// PUSH socket per peer it sends to, kept across frames. Security as for the coordinator socket:
// plain TCP only on loopback (the commands refuse anything else); with options.curve the PULL
// socket is a CURVE server with this node's own key pair, and the ZAP handler admits in its domain
// (kZapPeers) only the public keys handed to allow() (the coordinator's plans name the nodes it
// let in), and each PUSH authenticates with this node's key pair against the peer's
// public key. Pieces are never answered (PUSH/PULL is one-way): a malformed one is logged and
// dropped, and the exchange deadline deals with a piece that never comes.
class PeerLink {
public:
  PeerLink(zmq::context_t& ctx, const std::string& bind_endpoint, TransportOptions options = {});
  ~PeerLink();
  PeerLink(const PeerLink&) = delete;
  PeerLink& operator=(const PeerLink&) = delete;
  // The bound endpoint, a wildcard address (tcp://0.0.0.0:PORT) replaced by this host's name.
  [[nodiscard]] const std::string& endpoint() const { return endpoint_; }
  [[nodiscard]] std::string public_key() const; // "" without CURVE
  // CURVE: admits these Z85 public keys from now on (keys accumulate; no-op without CURVE).
  void allow(const std::vector<std::string>& keys);
  // Queues `m` for `to`; false when it could not be queued within a second.
  bool send(const PeerAddress& to, const Message& m);
  // The next decodable message until `until`, or nothing.
  std::optional<Message> receive(Clock::time_point until);
  [[nodiscard]] std::size_t rejected() const { return rejected_; }

private:
  void log(const std::string& line) const;
  TransportOptions options_;
  std::optional<ZapDomain> zap_; // before the sockets: outlives them
  zmq::context_t& ctx_;
  zmq::socket_t pull_;
  std::map<std::string, zmq::socket_t> push_;
  std::string endpoint_;
  std::size_t rejected_ = 0;
};

class NodeConnection {
public:
  // Connects and sends HELLO.
  NodeConnection(zmq::context_t& ctx, std::string endpoint, Hello hello,
                 TransportOptions options = {});
  // Waits at most `timeout`; heartbeats both ways; returns the next application message (WORK,
  // ERROR, BYE ...) or nothing. After `liveness` silent intervals it reconnects with a fresh
  // socket and says HELLO again (the coordinator may have restarted).
  std::optional<Message> poll(std::chrono::milliseconds timeout);
  void send(const Message& m);
  // BYE, then the socket is closed; the object is unusable afterwards.
  void close();

  [[nodiscard]] bool coordinator_alive() const;
  [[nodiscard]] int reconnects() const { return reconnects_; }

private:
  void open();
  void send_frames(const Frames& f);
  void log(const std::string& line) const;

  zmq::context_t& ctx_;
  std::string endpoint_;
  Hello hello_;
  TransportOptions options_;
  zmq::socket_t socket_;
  Clock::time_point last_seen_;
  Clock::time_point next_heartbeat_;
  int reconnects_ = 0;
};

} // namespace amrvr::cluster

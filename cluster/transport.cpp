#include "cluster/transport.hpp"

#include <algorithm>
#include <arpa/inet.h>
#include <array>
#include <atomic>
#include <cerrno>
#include <iostream>
#include <mutex>
#include <netinet/in.h>
#include <thread>
#include <unistd.h>

namespace amrvr::cluster {
namespace {

// An ERROR is never answered, even an undecodable one: two peers of different versions would
// otherwise bounce ERRORs forever.
bool is_error_command(const Frames& f) {
  return f.size() >= 2 && f[1].size() == 1 &&
         static_cast<std::uint8_t>(f[1][0]) == static_cast<std::uint8_t>(Command::Error);
}

void send_parts(zmq::socket_t& s, const std::string* first, const Frames& frames) {
  // dontwait: a full queue (a peer that stopped reading) drops the message instead of blocking
  // this loop; heartbeat expiry deals with such peers.
  if (first != nullptr &&
      !s.send(zmq::buffer(*first), zmq::send_flags::sndmore | zmq::send_flags::dontwait))
    return;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto more = i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
    (void)s.send(zmq::buffer(frames[i]), more | zmq::send_flags::dontwait);
  }
}

void wait_for_input(zmq::socket_t& s, Clock::time_point until) {
  const auto now = Clock::now();
  if (until <= now) return;
  // Round up so we never wake a hair early and spin.
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(until - now);
  zmq_pollitem_t items[] = {{s.handle(), 0, ZMQ_POLLIN, 0}};
  try {
    (void)zmq::poll(items, 1, ms);
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;
  }
}

void configure(zmq::socket_t& s, const TransportOptions& options) {
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::maxmsgsize, options.max_frame_bytes);
}

void check_key(const std::string& key, const char* what) {
  if (key.size() != 40)
    throw std::runtime_error(std::string("CURVE ") + what +
                             ": expected a 40-character Z85 key, got " +
                             std::to_string(key.size()) + " characters");
}

std::vector<std::string> binary_keys(const std::vector<std::string>& keys) {
  std::vector<std::string> bins;
  for (const auto& k : keys) {
    check_key(k, "allowed client key");
    std::array<std::uint8_t, 32> bin{};
    if (zmq_z85_decode(bin.data(), k.c_str()) == nullptr)
      throw std::runtime_error("CURVE allowed client key: not valid Z85: " + k);
    bins.emplace_back(reinterpret_cast<const char*>(bin.data()), bin.size());
  }
  return bins;
}

} // namespace

void set_curve_client(zmq::socket_t& s, const CurveSettings& own, const std::string& server_key,
                      const char* who, const char* server_what) {
  check_key(own.public_key, (std::string(who) + " public key").c_str());
  check_key(own.secret_key, (std::string(who) + " secret key").c_str());
  check_key(server_key, server_what);
  s.set(zmq::sockopt::curve_serverkey, server_key);
  s.set(zmq::sockopt::curve_publickey, own.public_key);
  s.set(zmq::sockopt::curve_secretkey, own.secret_key);
}

// Parts beyond this are drained and dropped, so a flood of parts cannot exhaust memory; decode()
// then reports the wrong frame count. 4 frames + the ROUTER's routing id + slack.
constexpr std::size_t kMaxParts = 8;

// One whole multipart message, without blocking; false when none is queued. ZeroMQ delivers the
// parts of a message atomically, so once the first is here the rest are too.
bool recv_parts(zmq::socket_t& s, std::vector<std::string>& parts) {
  zmq::message_t msg;
  if (!s.recv(msg, zmq::recv_flags::dontwait)) return false;
  parts.clear();
  for (;;) {
    if (parts.size() < kMaxParts) parts.emplace_back(msg.to_string());
    if (!msg.more()) return true;
    if (!s.recv(msg, zmq::recv_flags::none)) return true;
  }
}

bool is_loopback(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  // The address is parsed, never matched by prefix: "tcp://127.evil.example:5555" is a name that
  // resolves anywhere. Loopback is a numeric IPv4 address in 127.0.0.0/8, the IPv6 address ::1
  // in brackets, or the name "localhost" exactly; a port (or *) must follow. ZeroMQ's
  // "source;destination" form and every other name need CURVE.
  const std::string rest = endpoint.substr(6);
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon + 1 >= rest.size()) return false;
  const std::string host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  if (port != "*" &&
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  if (host == "localhost") return true;
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    in6_addr a6{};
    return inet_pton(AF_INET6, host.substr(1, host.size() - 2).c_str(), &a6) == 1 &&
           IN6_IS_ADDR_LOOPBACK(&a6);
  }
  in_addr a4{};
  if (inet_pton(AF_INET, host.c_str(), &a4) != 1) return false;
  return (ntohl(a4.s_addr) >> 24U) == 127U;
}

// ---- ZapHandler ----------------------------------------------------------------------------

std::shared_ptr<ZapHandler> ZapHandler::of(zmq::context_t& ctx) {
  // libzmq allows one bind of the ZAP endpoint per context: every socket of a context shares it.
  static std::mutex mutex;
  static std::map<void*, std::weak_ptr<ZapHandler>> handlers;
  const std::lock_guard lock(mutex);
  std::erase_if(handlers, [](const auto& kv) { return kv.second.expired(); });
  auto& slot = handlers[ctx.handle()];
  if (auto h = slot.lock()) return h;
  std::shared_ptr<ZapHandler> h(new ZapHandler(ctx));
  slot = h;
  return h;
}

ZapHandler::ZapHandler(zmq::context_t& ctx) : socket_(ctx, zmq::socket_type::rep) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { run(); });
}

ZapHandler::~ZapHandler() {
  stop_ = true;
  thread_.join();
}

void ZapHandler::serve(const std::string& domain, const CurveSettings& settings, LogFn log) {
  Domain d{{}, settings.allow_any_key, std::move(log)};
  for (auto& b : binary_keys(settings.allowed_clients))
    if (std::find(d.keys.begin(), d.keys.end(), b) == d.keys.end()) d.keys.push_back(std::move(b));
  const std::lock_guard lock(mutex_);
  if (!domains_.emplace(domain, std::move(d)).second)
    throw std::runtime_error("CURVE: ZAP domain " + domain +
                             " is already served in this ZeroMQ context");
}

void ZapHandler::allow(const std::string& domain, const std::vector<std::string>& keys) {
  auto bins = binary_keys(keys);
  const std::lock_guard lock(mutex_);
  const auto it = domains_.find(domain);
  AMRVR_ASSERT_MSG(it != domains_.end(), "ZapHandler::allow before serve");
  for (auto& b : bins)
    if (std::find(it->second.keys.begin(), it->second.keys.end(), b) == it->second.keys.end())
      it->second.keys.push_back(std::move(b));
}

void ZapHandler::forget(const std::string& domain) {
  const std::lock_guard lock(mutex_);
  domains_.erase(domain);
}

ZapDomain::ZapDomain(zmq::context_t& ctx, std::string domain, const CurveSettings& settings,
                     ZapHandler::LogFn log)
    : handler_(ZapHandler::of(ctx)), domain_(std::move(domain)) {
  handler_->serve(domain_, settings, std::move(log));
}

ZapDomain::~ZapDomain() {
  handler_->forget(domain_);
}

bool ZapHandler::admits(const std::string& domain, const std::string& key, LogFn& log) {
  const std::lock_guard lock(mutex_);
  const auto it = domains_.find(domain);
  if (it == domains_.end()) return false;
  log = it->second.log;
  if (it->second.any_key) return true;
  const auto& keys = it->second.keys;
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

void ZapHandler::run() {
  std::vector<std::string> req;
  while (!stop_) {
    zmq_pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
    try {
      if (zmq::poll(items, 1, std::chrono::milliseconds{50}) <= 0) continue;
    } catch (const zmq::error_t&) {
      continue;
    }
    if (!recv_parts(socket_, req)) continue;
    // version, request id, domain, address, identity, mechanism, credentials...
    const bool well_formed = req.size() >= 6 && req[0] == "1.0";
    bool ok = false;
    LogFn log;
    if (well_formed && req[5] == "CURVE" && req.size() >= 7) ok = admits(req[2], req[6], log);
    if (!ok && well_formed) {
      const std::string line =
          "CURVE client from " + req[3] + " refused on " +
          (req[2].empty() ? std::string("a socket without a ZAP domain") : req[2]) +
          ": key not allowed there";
      if (log)
        log(line);
      else
        std::cerr << "amrvr: " << line << '\n';
    }
    const Frames reply{"1.0",
                       req.size() > 1 ? req[1] : std::string(),
                       ok ? "200" : "400",
                       ok ? "OK" : "client key not allowed",
                       "",
                       ""};
    send_parts(socket_, nullptr, reply);
  }
}

std::string printable(const NodeId& id) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char c : id) {
    const auto u = static_cast<unsigned char>(c);
    out.push_back(kHex[u >> 4]);
    out.push_back(kHex[u & 15u]);
  }
  return out;
}

// ---- Coordinator ---------------------------------------------------------------------------

Coordinator::Coordinator(zmq::context_t& ctx, const std::string& endpoint, TransportOptions options)
    : options_(std::move(options)) {
  if (options_.curve) {
    const CurveSettings& c = *options_.curve;
    check_key(c.public_key, "server public key");
    check_key(c.secret_key, "server secret key");
    zap_.emplace(ctx, kZapNodes, c, [this](const std::string& line) { log(line); });
  }
  socket_ = zmq::socket_t(ctx, zmq::socket_type::router);
  configure(socket_, options_);
  if (options_.curve) {
    socket_.set(zmq::sockopt::curve_server, true);
    socket_.set(zmq::sockopt::curve_publickey, options_.curve->public_key);
    socket_.set(zmq::sockopt::curve_secretkey, options_.curve->secret_key);
    socket_.set(zmq::sockopt::zap_domain, kZapNodes);
  }
  try {
    socket_.bind(endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("coordinator: cannot bind " + endpoint + ": " + e.what());
  }
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
  next_heartbeat_ = Clock::now() + options_.heartbeat.interval;
}

Coordinator::~Coordinator() {
  socket_.close(); // before the ZAP handler goes
}

void Coordinator::log(const std::string& line) const {
  if (options_.log)
    options_.log(line);
  else
    std::cerr << "amrvr coordinator: " << line << '\n';
}

std::vector<CoordinatorEvent> Coordinator::poll(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  std::vector<CoordinatorEvent> events;
  std::vector<std::string> parts;
  for (;;) {
    // Bounded drain: a flood from one peer cannot starve the timers.
    for (int i = 0; i < 1000 && recv_parts(socket_, parts); ++i)
      handle(std::move(parts), events);
    timers(events);
    const auto now = Clock::now();
    if (!events.empty() || now >= deadline) return events;
    auto wake = std::min(deadline, next_heartbeat_);
    for (const auto& n : nodes_)
      wake = std::min(wake, n.last_seen + options_.heartbeat.expiry());
    wait_for_input(socket_, wake);
  }
}

void Coordinator::handle(std::vector<std::string> parts, std::vector<CoordinatorEvent>& events) {
  if (parts.empty()) return;
  const NodeId id = std::move(parts.front());
  const Frames frames(std::make_move_iterator(parts.begin() + 1),
                      std::make_move_iterator(parts.end()));
  const auto it =
      std::find_if(nodes_.begin(), nodes_.end(), [&](const NodeInfo& n) { return n.id == id; });
  const bool known = it != nodes_.end();
  if (known) it->last_seen = Clock::now(); // garbage is still a sign of life

  Message m;
  try {
    m = decode(frames, options_.limits);
  } catch (const ProtocolError& e) {
    if (is_error_command(frames)) {
      log("undecodable ERROR from node " + printable(id) + " (not answered): " + e.what());
      return;
    }
    reject(id, error_reply(e), events);
    return;
  }
  switch (command_of(m)) {
  case Command::Hello: {
    const auto& hello = std::get<Hello>(m);
    if (known) {
      it->hello = hello;
    } else {
      // A node that reconnects (it found us silent) comes back with a new routing id: its old
      // entry is a zombie that would take work and never answer. Names are unique per process
      // (HOST:PID by default), so the old entry goes now instead of at its heartbeat expiry.
      const auto old = std::find_if(nodes_.begin(), nodes_.end(), [&](const NodeInfo& n) {
        return !hello.name.empty() && n.hello.name == hello.name;
      });
      if (old != nodes_.end()) {
        log("node " + hello.name + " reconnected as " + printable(id) + " (was " +
            printable(old->id) + ")");
        events.push_back({CoordinatorEvent::Kind::Left, old->id, std::nullopt, hello.name});
        nodes_.erase(old);
      }
      nodes_.push_back({id, hello, Clock::now()});
    }
    events.push_back({CoordinatorEvent::Kind::Joined, id, m, hello.name});
    return;
  }
  case Command::Heartbeat:
    if (!known) reject(id, {ErrorCode::NotRegistered, 0, "HEARTBEAT before HELLO"}, events);
    return;
  case Command::Bye:
    if (known) {
      events.push_back({CoordinatorEvent::Kind::Left, id, std::nullopt, it->hello.name});
      nodes_.erase(it);
    }
    return;
  default:
    if (!known) {
      if (command_of(m) != Command::Error)
        reject(
            id,
            {ErrorCode::NotRegistered, 0, std::string(to_string(command_of(m))) + " before HELLO"},
            events);
      return;
    }
    events.push_back({CoordinatorEvent::Kind::Received, id, std::move(m), {}});
    return;
  }
}

void Coordinator::reject(const NodeId& node, const Error& reply,
                         std::vector<CoordinatorEvent>& events) {
  log("rejected a message from node " + printable(node) + ": " + reply.message);
  send(node, reply);
  events.push_back({CoordinatorEvent::Kind::Rejected, node, std::nullopt, reply.message});
}

void Coordinator::timers(std::vector<CoordinatorEvent>& events) {
  const auto now = Clock::now();
  if (now >= next_heartbeat_) {
    for (const auto& n : nodes_)
      send(n.id, Heartbeat{});
    next_heartbeat_ = now + options_.heartbeat.interval;
  }
  for (auto it = nodes_.begin(); it != nodes_.end();) {
    const auto silent = std::chrono::duration_cast<std::chrono::milliseconds>(now - it->last_seen);
    if (silent >= options_.heartbeat.expiry()) {
      const std::string what = "node " + it->hello.name + " (" + printable(it->id) +
                               ") silent for " + std::to_string(silent.count()) +
                               " ms: declared dead";
      log(what);
      events.push_back({CoordinatorEvent::Kind::Died, it->id, std::nullopt, what});
      it = nodes_.erase(it);
    } else {
      ++it;
    }
  }
}

void Coordinator::send(const NodeId& node, const Message& m) {
  send_parts(socket_, &node, encode(m, options_.limits));
}

std::vector<NodeId> Coordinator::live_nodes() const {
  std::vector<NodeId> out;
  for (const auto& n : nodes_)
    out.push_back(n.id);
  return out;
}

const NodeInfo* Coordinator::find(const NodeId& node) const {
  const auto it =
      std::find_if(nodes_.begin(), nodes_.end(), [&](const NodeInfo& n) { return n.id == node; });
  return it == nodes_.end() ? nullptr : &*it;
}

// ---- PeerLink ------------------------------------------------------------------------------

PeerLink::PeerLink(zmq::context_t& ctx, const std::string& bind_endpoint, TransportOptions options)
    : options_(std::move(options)), ctx_(ctx) {
  if (options_.curve) {
    check_key(options_.curve->public_key, "node public key");
    check_key(options_.curve->secret_key, "node secret key");
    // Nobody at first: allow() names the nodes of each plan.
    zap_.emplace(ctx, kZapPeers, CurveSettings{}, [this](const std::string& line) { log(line); });
  }
  pull_ = zmq::socket_t(ctx, zmq::socket_type::pull);
  configure(pull_, options_);
  if (options_.curve) {
    pull_.set(zmq::sockopt::curve_server, true);
    pull_.set(zmq::sockopt::curve_publickey, options_.curve->public_key);
    pull_.set(zmq::sockopt::curve_secretkey, options_.curve->secret_key);
    pull_.set(zmq::sockopt::zap_domain, kZapPeers);
  }
  try {
    pull_.bind(bind_endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("node: cannot bind the peer socket " + bind_endpoint + ": " +
                             e.what());
  }
  endpoint_ = pull_.get(zmq::sockopt::last_endpoint);
  const std::string wildcard = "tcp://0.0.0.0:";
  if (endpoint_.rfind(wildcard, 0) == 0) {
    char host[256] = {};
    (void)gethostname(host, sizeof host - 1);
    endpoint_ = "tcp://" + std::string(host) + ":" + endpoint_.substr(wildcard.size());
  }
}

PeerLink::~PeerLink() {
  push_.clear();
  pull_.close(); // before the ZAP handler goes
}

void PeerLink::log(const std::string& line) const {
  if (options_.log)
    options_.log(line);
  else
    std::cerr << "amrvr node: " << line << '\n';
}

std::string PeerLink::public_key() const {
  return options_.curve ? options_.curve->public_key : std::string();
}

void PeerLink::allow(const std::vector<std::string>& keys) {
  if (zap_) zap_->allow(keys);
}

bool PeerLink::send(const PeerAddress& to, const Message& m) {
  auto it = push_.find(to.endpoint);
  if (it == push_.end()) {
    zmq::socket_t s(ctx_, zmq::socket_type::push);
    configure(s, options_);
    s.set(zmq::sockopt::sndtimeo, 1000);
    if (options_.curve) {
      if (to.public_key.empty())
        throw std::runtime_error("peer " + to.endpoint +
                                 ": no CURVE key, and this node uses CURVE");
      set_curve_client(s, *options_.curve, to.public_key, "node", "peer public key");
    }
    try {
      s.connect(to.endpoint);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("node: cannot connect to peer " + to.endpoint + ": " + e.what());
    }
    it = push_.emplace(to.endpoint, std::move(s)).first;
  }
  const Frames f = encode(m, options_.limits);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const auto more = i + 1 < f.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
    if (!it->second.send(zmq::buffer(f[i]), more)) return false;
  }
  return true;
}

std::optional<Message> PeerLink::receive(Clock::time_point until) {
  std::vector<std::string> parts;
  for (;;) {
    while (recv_parts(pull_, parts)) {
      try {
        return decode(parts, options_.limits);
      } catch (const ProtocolError& e) {
        ++rejected_;
        log(std::string("dropped a malformed message on the peer socket: ") + e.what());
      }
    }
    if (Clock::now() >= until) return std::nullopt;
    wait_for_input(pull_, until);
  }
}

// ---- NodeConnection ------------------------------------------------------------------------

NodeConnection::NodeConnection(zmq::context_t& ctx, std::string endpoint, Hello hello,
                               TransportOptions options)
    : ctx_(ctx), endpoint_(std::move(endpoint)), hello_(std::move(hello)),
      options_(std::move(options)) {
  open();
}

void NodeConnection::log(const std::string& line) const {
  if (options_.log)
    options_.log(line);
  else
    std::cerr << "amrvr node: " << line << '\n';
}

void NodeConnection::open() {
  socket_ = zmq::socket_t(ctx_, zmq::socket_type::dealer);
  configure(socket_, options_);
  if (options_.curve) {
    set_curve_client(socket_, *options_.curve, options_.curve->server_public_key, "node",
                     "coordinator public key");
  }
  try {
    socket_.connect(endpoint_);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("node: cannot connect to " + endpoint_ + ": " + e.what());
  }
  const auto now = Clock::now();
  last_seen_ = now;
  next_heartbeat_ = now + options_.heartbeat.interval;
  send(hello_);
}

void NodeConnection::send_frames(const Frames& f) {
  AMRVR_ASSERT_MSG(socket_.handle() != nullptr, "NodeConnection used after close()");
  send_parts(socket_, nullptr, f);
}

void NodeConnection::send(const Message& m) {
  send_frames(encode(m, options_.limits));
}

std::optional<Message> NodeConnection::poll(std::chrono::milliseconds timeout) {
  AMRVR_ASSERT_MSG(socket_.handle() != nullptr, "NodeConnection used after close()");
  const auto deadline = Clock::now() + timeout;
  std::vector<std::string> parts;
  for (;;) {
    auto now = Clock::now();
    if (now - last_seen_ >= options_.heartbeat.expiry()) {
      log("coordinator at " + endpoint_ + " silent; reconnecting");
      ++reconnects_;
      open();
      now = Clock::now();
    }
    if (now >= next_heartbeat_) {
      send(Heartbeat{});
      next_heartbeat_ = now + options_.heartbeat.interval;
    }
    while (recv_parts(socket_, parts)) {
      last_seen_ = Clock::now();
      Message m;
      try {
        m = decode(parts, options_.limits);
      } catch (const ProtocolError& e) {
        log(std::string("rejected a message from the coordinator: ") + e.what());
        if (!is_error_command(parts)) send(error_reply(e));
        continue;
      }
      if (std::holds_alternative<Heartbeat>(m)) continue;
      if (const auto* err = std::get_if<Error>(&m); err && err->code == ErrorCode::NotRegistered) {
        send(hello_); // the coordinator forgot us (declared dead, or restarted)
        continue;
      }
      return m;
    }
    if (now >= deadline) return std::nullopt;
    wait_for_input(socket_,
                   std::min({deadline, next_heartbeat_, last_seen_ + options_.heartbeat.expiry()}));
  }
}

void NodeConnection::close() {
  if (socket_.handle() == nullptr) return;
  send(Bye{});
  // LINGER 0 would discard the BYE still queued; a short bounded linger lets it go out.
  socket_.set(zmq::sockopt::linger, 200);
  socket_.close();
}

bool NodeConnection::coordinator_alive() const {
  return Clock::now() - last_seen_ < options_.heartbeat.expiry();
}

} // namespace amrvr::cluster

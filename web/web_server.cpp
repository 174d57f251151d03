#include "web/web_server.hpp"

#include "core/error.hpp"
#include "web/page_assets.hpp"

#include <boost/asio/ssl.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>
#include <vector>

namespace amrvr::web {

namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using TlsStream = beast::ssl_stream<beast::tcp_stream>;

constexpr std::size_t kMaxQueuedTexts = 16; // per connection; more are dropped
constexpr auto kHttpTimeout = std::chrono::seconds(30);

double ms(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

// Boost 1.74's Beast has its own string_view.
std::string_view sv(beast::string_view s) {
  return {s.data(), s.size()};
}
beast::string_view bsv(std::string_view s) {
  return {s.data(), s.size()};
}

} // namespace

// What the render thread holds of a browser: it may only hand over messages.
class Connection {
public:
  virtual ~Connection() = default;
  virtual void send_text(std::string text) = 0;
  virtual void send_frame(std::string bytes) = 0;
};

struct WebServer::Impl {
  struct Client {
    Client(ClientView v, std::weak_ptr<Connection> c) : view(std::move(v)), connection(c) {}
    ClientView view; // after every event so far
    std::optional<ClientView> pending;
    Clock::time_point arrived;
    std::uint32_t superseded = 0;
    std::weak_ptr<Connection> connection;
  };

  Impl(WebServerOptions o, render::Scene b, DataInfo i, cluster::RemoteRenderFn r)
      : options(std::move(o)), base(std::move(b)), info(std::move(i)), render(std::move(r)),
        acceptor(ioc) {}

  WebServerOptions options;
  render::Scene base;
  DataInfo info;
  cluster::RemoteRenderFn render;
  std::optional<net::ssl::context> ssl; // outlives the io_context's connections
  net::io_context ioc;
  tcp::acceptor acceptor;
  std::vector<std::thread> threads;

  mutable std::mutex mutex; // guards clients, last_served, stats
  std::condition_variable requested;
  std::map<std::uint64_t, Client> clients;
  std::uint64_t next_id = 1;
  std::uint64_t last_served = 0;
  WebServerStats stats;

  void log(const std::string& line) const {
    if (options.log)
      options.log(line);
    else
      std::cerr << "amrvr web: " << line << '\n';
  }

  void count(std::uint64_t WebServerStats::*field) {
    const std::lock_guard lock(mutex);
    ++(stats.*field);
  }

  // Why an upgrade to `target` is refused (an HTTP status and text), or nothing.
  std::optional<std::pair<http::status, std::string>> refusal(std::string_view target) {
    if (target_path(target) != "/ws") return std::pair{http::status::not_found, "not found"};
    if (!options.token.empty() && !same_token(query_value(target, "token"), options.token)) {
      count(&WebServerStats::refused);
      log("refused a WebSocket: wrong or missing token");
      return std::pair{http::status::forbidden, "wrong or missing token"};
    }
    const std::lock_guard lock(mutex);
    if (clients.size() >= options.max_clients) {
      ++stats.refused;
      return std::pair{http::status::service_unavailable, "too many browsers"};
    }
    return std::nullopt;
  }

  // A browser whose WebSocket is open: its id and the hello message, or none when full.
  std::optional<std::pair<std::uint64_t, std::string>> add(std::weak_ptr<Connection> c) {
    const std::lock_guard lock(mutex);
    if (clients.size() >= options.max_clients) return std::nullopt;
    const std::uint64_t id = next_id++;
    auto it = clients.try_emplace(id, ClientView(base, info), c).first;
    return std::pair{id, hello_json(info, it->second.view, options.limits, options.moving_scale)};
  }

  void remove(std::uint64_t id) {
    const std::lock_guard lock(mutex);
    clients.erase(id);
  }

  // An event from browser `id` (on its connection's strand): the error to answer, or "".
  std::string on_event(std::uint64_t id, const std::string& text) {
    std::optional<ClientView> view;
    {
      const std::lock_guard lock(mutex);
      const auto it = clients.find(id);
      if (it == clients.end()) return {};
      view = it->second.view;
    }
    try {
      view->apply(text, options.limits);
    } catch (const DataError& e) {
      count(&WebServerStats::rejected);
      return error_json(view->id(), e.what());
    }
    {
      const std::lock_guard lock(mutex);
      const auto it = clients.find(id);
      if (it == clients.end()) return {};
      Client& c = it->second;
      c.view = *view;
      if (c.pending) {
        ++c.superseded;
        ++stats.superseded;
      }
      c.pending = std::move(view);
      c.arrived = Clock::now();
    }
    requested.notify_one();
    return {};
  }

  bool any_pending() const {
    return std::any_of(clients.begin(), clients.end(),
                       [](const auto& kv) { return kv.second.pending.has_value(); });
  }

  // Round robin: the first browser after the last one served that has an event waiting.
  bool render_one(std::unique_lock<std::mutex>& lock) {
    auto next = clients.end();
    for (auto it = clients.upper_bound(last_served); it != clients.end() && next == clients.end();
         ++it)
      if (it->second.pending) next = it;
    for (auto it = clients.begin(); it != clients.end() && next == clients.end(); ++it)
      if (it->second.pending) next = it;
    if (next == clients.end()) return false;
    const std::uint64_t id = next->first;
    last_served = id;
    Client& c = next->second;
    const ClientView view = std::move(*c.pending);
    c.pending.reset();
    const std::uint32_t superseded = std::exchange(c.superseded, 0);
    const auto start = Clock::now();
    const double queued_ms = ms(start - c.arrived);
    const std::shared_ptr<Connection> connection = c.connection.lock();
    lock.unlock(); // events keep arriving while this frame renders
    if (!connection) return true;

    std::string message;
    try {
      const render::Scene scene = view.scene(base, options.moving_scale);
      const cluster::RenderedImage r = render(scene);
      const auto rendered = Clock::now();
      const cluster::EncodedFrame e = cluster::encode_frame(
          r, scene.frame.background, view.moving(), options.jpeg_quality, options.png_level);
      const nlohmann::json header{
          {"type", "frame"},
          {"id", view.id()},
          {"encoding", e.encoding == cluster::remote::Encoding::Jpeg ? "jpeg" : "png"},
          {"width", r.image.width},
          {"height", r.image.height},
          {"render_ms", ms(rendered - start)},
          {"encode_ms", ms(Clock::now() - rendered)},
          {"queued_ms", queued_ms},
          {"superseded", superseded},
          {"bytes", e.bytes.size()},
          {"view", nlohmann::json::parse(view.to_json())}};
      const std::string h = header.dump();
      const auto n = static_cast<std::uint32_t>(h.size());
      message.reserve(4 + h.size() + e.bytes.size());
      for (int i = 0; i < 4; ++i)
        message.push_back(static_cast<char>((n >> (8 * i)) & 0xffU));
      message += h;
      message += e.bytes;
    } catch (const std::exception& e) {
      count(&WebServerStats::failed);
      log("browser " + std::to_string(id) + ": " + e.what()); // `next` may be gone by now
      connection->send_text(error_json(view.id(), e.what()));
      return true;
    }
    count(&WebServerStats::frames);
    connection->send_frame(std::move(message));
    return true;
  }

  void accept();
};

namespace {

template <class Stream> constexpr bool kTls = std::is_same_v<Stream, TlsStream>;

// One browser's WebSocket, on its own strand.
template <class Stream>
class WsConnection final : public Connection,
                           public std::enable_shared_from_this<WsConnection<Stream>> {
public:
  WsConnection(Stream&& s, WebServer::Impl& server) : ws_(std::move(s)), server_(server) {}

  void run(http::request<http::string_body> request) {
    request_ = std::move(request);
    // Pings find a browser that vanished without closing; the handshake gets 30 s.
    ws_.set_option(
        websocket::stream_base::timeout{std::chrono::seconds(30), std::chrono::seconds(60), true});
    ws_.read_message_max(server_.options.max_message_bytes);
    ws_.async_accept(request_,
                     beast::bind_front_handler(&WsConnection::on_accept, this->shared_from_this()));
  }

  void send_text(std::string text) override {
    net::post(ws_.get_executor(), [self = this->shared_from_this(), t = std::move(text)]() mutable {
      if (self->texts_.size() >= kMaxQueuedTexts) return;
      self->texts_.push_back(std::move(t));
      self->write_next();
    });
  }

  void send_frame(std::string bytes) override {
    net::post(ws_.get_executor(),
              [self = this->shared_from_this(), b = std::move(bytes)]() mutable {
                if (self->frame_) self->server_.count(&WebServerStats::dropped);
                self->frame_ = std::move(b);
                self->write_next();
              });
  }

private:
  void on_accept(beast::error_code ec) {
    if (ec) return;
    const auto added = server_.add(this->weak_from_this());
    if (!added) {
      ws_.async_close(websocket::close_code::try_again_later,
                      [self = this->shared_from_this()](beast::error_code) {});
      return;
    }
    id_ = added->first;
    texts_.push_back(added->second);
    write_next();
    read();
  }

  void read() {
    ws_.async_read(buffer_,
                   beast::bind_front_handler(&WsConnection::on_read, this->shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) { // closed, vanished, or a message over the limit (Beast closes with "too big")
      closed_ = true;
      server_.remove(id_);
      return;
    }
    std::string error;
    if (!ws_.got_text()) {
      server_.count(&WebServerStats::rejected);
      error = error_json(0, "message: expected a JSON text message, got a binary one");
    } else {
      error = server_.on_event(id_, beast::buffers_to_string(buffer_.data()));
    }
    buffer_.consume(buffer_.size());
    if (!error.empty() && texts_.size() < kMaxQueuedTexts) {
      texts_.push_back(std::move(error));
      write_next();
    }
    read();
  }

  void write_next() {
    if (writing_ || closed_) return;
    if (!texts_.empty()) {
      current_ = std::move(texts_.front());
      texts_.pop_front();
      ws_.text(true);
    } else if (frame_) {
      current_ = std::move(*frame_);
      frame_.reset();
      ws_.binary(true);
    } else {
      return;
    }
    writing_ = true;
    ws_.async_write(net::buffer(current_),
                    beast::bind_front_handler(&WsConnection::on_write, this->shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    writing_ = false;
    if (ec) {
      closed_ = true;
      return;
    }
    write_next();
  }

  websocket::stream<Stream> ws_;
  WebServer::Impl& server_;
  http::request<http::string_body> request_;
  beast::flat_buffer buffer_;
  std::uint64_t id_ = 0;
  std::deque<std::string> texts_;
  std::optional<std::string> frame_; // only the newest waits
  std::string current_;              // being written
  bool writing_ = false;
  bool closed_ = false;
};

// One HTTP connection: the page's files, 404, or the upgrade to a WebSocket.
template <class Stream>
class HttpConnection final : public std::enable_shared_from_this<HttpConnection<Stream>> {
public:
  template <class... Args>
  explicit HttpConnection(WebServer::Impl& server, Args&&... args)
      : stream_(std::forward<Args>(args)...), server_(server) {}

  void run() {
    if constexpr (kTls<Stream>) {
      beast::get_lowest_layer(stream_).expires_after(kHttpTimeout);
      stream_.async_handshake(net::ssl::stream_base::server,
                              [self = this->shared_from_this()](beast::error_code ec) {
                                if (!ec) self->read();
                              });
    } else {
      read();
    }
  }

private:
  void read() {
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(server_.options.max_request_bytes));
    parser_->body_limit(server_.options.max_request_bytes);
    beast::get_lowest_layer(stream_).expires_after(kHttpTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpConnection::on_read, this->shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) { // end of stream, timeout, or a request over the limits: just close
      close();
      return;
    }
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      if (const auto why = server_.refusal(sv(req.target()))) {
        respond(req, why->first, "text/plain; charset=utf-8", why->second, false);
        return;
      }
      beast::get_lowest_layer(stream_).expires_never(); // the WebSocket keeps its own timeouts
      std::make_shared<WsConnection<Stream>>(std::move(stream_), server_)->run(std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      respond(req, http::status::method_not_allowed, "text/plain; charset=utf-8",
              "method not allowed", false);
      return;
    }
    const PageAsset* a = find_page_asset(target_path(sv(req.target())));
    if (a == nullptr) {
      respond(req, http::status::not_found, "text/plain; charset=utf-8", "not found",
              req.keep_alive());
      return;
    }
    respond(req, http::status::ok, a->content_type, a->body, req.keep_alive());
  }

  void respond(const http::request<http::string_body>& req, http::status status,
               std::string_view type, std::string_view body, bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(status, req.version());
    res->set(http::field::server, "amrvr");
    res->set(http::field::content_type, bsv(type));
    res->set(http::field::cache_control, "no-store");
    res->set("X-Content-Type-Options", "nosniff");
    // The page loads only its own files and talks only to this server.
    res->set("Content-Security-Policy",
             "default-src 'self'; img-src 'self' blob:; connect-src 'self' ws: wss:");
    res->keep_alive(keep_alive);
    if (req.method() != http::verb::head) res->body() = std::string(body);
    res->prepare_payload();
    http::async_write(
        stream_, *res,
        [self = this->shared_from_this(), res, keep_alive](beast::error_code ec, std::size_t) {
          if (ec || !keep_alive)
            self->close();
          else
            self->read();
        });
  }

  void close() {
    beast::error_code ignored;
    beast::get_lowest_layer(stream_).socket().shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(stream_).close();
  }

  Stream stream_;
  WebServer::Impl& server_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

} // namespace

void WebServer::Impl::accept() {
  acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec == net::error::operation_aborted) return;
      log("accept: " + ec.message());
    } else if (ssl) {
      std::make_shared<HttpConnection<TlsStream>>(*this, std::move(socket), *ssl)->run();
    } else {
      std::make_shared<HttpConnection<beast::tcp_stream>>(*this, std::move(socket))->run();
    }
    accept();
  });
}

WebServer::WebServer(WebServerOptions options, render::Scene base, DataInfo info,
                     cluster::RemoteRenderFn render)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(base), std::move(info),
                                   std::move(render))) {
  Impl& s = *impl_;
  AMRVR_ASSERT(s.render != nullptr);
  const WebServerOptions& o = s.options;
  check_exposure("--http", o.address, !o.token.empty(), o.tls_cert, o.tls_key);
  if (!o.tls_cert.empty()) {
    s.ssl.emplace(net::ssl::context::tls_server);
    s.ssl->set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                       net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 |
                       net::ssl::context::no_tlsv1_1);
    try {
      s.ssl->use_certificate_chain_file(o.tls_cert);
    } catch (const boost::system::system_error& e) {
      throw DataError(o.tls_cert + ": --tls-cert: expected a PEM certificate chain: " + e.what());
    }
    try {
      s.ssl->use_private_key_file(o.tls_key, net::ssl::context::pem);
    } catch (const boost::system::system_error& e) {
      throw DataError(o.tls_key +
                      ": --tls-key: expected the certificate's PEM private key: " + e.what());
    }
  }
  const std::string host = o.address.host == "localhost" ? "127.0.0.1" : o.address.host;
  const tcp::endpoint ep(net::ip::make_address(host), o.address.port);
  try {
    s.acceptor.open(ep.protocol());
    s.acceptor.set_option(net::socket_base::reuse_address(true));
    s.acceptor.bind(ep);
    s.acceptor.listen(net::socket_base::max_listen_connections);
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("--http " + o.address.host + ":" + std::to_string(o.address.port) +
                             ": cannot listen: " + e.what());
  }
  s.accept();
  for (int i = 0; i < std::max(1, o.io_threads); ++i)
    s.threads.emplace_back([&s] {
      for (;;) {
        try {
          s.ioc.run();
          return; // stopped
        } catch (const std::exception& e) {
          // A network thread must not end while the server lives: log and go on.
          s.log(std::string("network thread: ") + e.what());
        }
      }
    });
}

WebServer::~WebServer() {
  impl_->ioc.stop();
  for (auto& t : impl_->threads)
    t.join();
}

unsigned short WebServer::port() const {
  return impl_->acceptor.local_endpoint().port();
}

bool WebServer::poll(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  (void)impl_->requested.wait_for(lock, timeout, [this] { return impl_->any_pending(); });
  return impl_->render_one(lock);
}

WebServerStats WebServer::stats() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

std::size_t WebServer::clients() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->clients.size();
}

} // namespace amrvr::web

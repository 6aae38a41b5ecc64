// The network side of the console (Boost.Beast): the listener (capped connections, a back-off
// when descriptors run out), one HTTP session per connection (each request's head checked by
// the RequestGuard, then handed to Api), the WebSocket /api/live clients, the timer that
// flushes the live events. Two I/O threads; the scan and the devices run on the controller's.

#include "palp/console/server.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include <utility>  // before Boost.Asio, whose awaitable.hpp uses std::exchange without it

#include <fmt/format.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "palp/console/api.hpp"
#include "palp/console/connection_limit.hpp"
#include "palp/console/console_token.hpp"
#include "palp/console/control_lease.hpp"
#include "palp/console/live_hub.hpp"
#include "palp/console/render_cache.hpp"
#include "palp/console/request_guard.hpp"
#include "palp/console/scan_controller.hpp"

namespace palp::console {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr auto kRequestTimeout = std::chrono::seconds(30);
constexpr std::size_t kHeaderLimitBytes = std::size_t{16} * 1024;

struct Shared {
  Api& api;
  LiveHub& hub;
  const ServerOptions& options;
  const RequestGuard& guard;
};

using SlotPtr = std::unique_ptr<ConnectionSlots::Slot>;

ApiResponse json_error(int status, const std::string& message) {
  return {status, "application/json", nlohmann::json{{"error", message}}.dump(), {}};
}

class WsSession : public LiveClient, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, Shared shared, SlotPtr slot)
      : ws_(std::move(socket)),
        shared_(shared),
        queue_(shared.options.live_queue_messages),
        slot_(std::move(slot)) {}

  void accept(const http::request<http::string_body>& request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(4096);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->shared_.hub.subscribe(self);
      self->read();
    });
  }

  bool offer(const LiveMessage& message) override {
    if (closed_.load() || !queue_.push(message)) return false;
    net::post(ws_.get_executor(), [self = shared_from_this()] { self->write_next(); });
    return true;
  }

  void drop() override {
    closed_.store(true);
    net::post(ws_.get_executor(), [self = shared_from_this()] {
      beast::error_code ignored;
      beast::get_lowest_layer(self->ws_).socket().close(ignored);
    });
  }

 private:
  // What clients send is read and ignored; a read error is the client leaving.
  void read() {
    ws_.async_read(incoming_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->closed_.store(true);
        self->shared_.hub.unsubscribe(self.get());
        return;
      }
      self->incoming_.consume(self->incoming_.size());
      self->read();
    });
  }

  void write_next() {
    if (writing_ || closed_.load()) return;
    auto message = queue_.pop();
    if (!message) return;
    writing_ = true;
    ws_.text(true);
    ws_.async_write(net::buffer(**message),
                    [self = shared_from_this(), message](beast::error_code ec, std::size_t) {
                      self->writing_ = false;
                      if (ec) {
                        self->closed_.store(true);
                        return;
                      }
                      self->write_next();
                    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  Shared shared_;
  BoundedQueue queue_;
  beast::flat_buffer incoming_;
  bool writing_ = false;  // on the session's strand only
  std::atomic<bool> closed_{false};
  SlotPtr slot_;
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, Shared shared, SlotPtr slot)
      : stream_(std::move(socket)), shared_(shared), slot_(std::move(slot)) {
    beast::error_code ec;
    const auto peer = stream_.socket().remote_endpoint(ec);
    if (!ec) remote_address_ = peer.address().to_string();
  }

  void read() {
    parser_.emplace();
    parser_->body_limit(shared_.options.body_limit_bytes);
    parser_->header_limit(kHeaderLimitBytes);
    stream_.expires_after(kRequestTimeout);
    http::async_read_header(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_header(ec); });
  }

 private:
  // The head is checked before the body is read: a refused request's body is never looked at.
  void on_header(beast::error_code ec) {
    if (ec == http::error::header_limit) {
      send(json_error(431, fmt::format("request headers larger than {} bytes", kHeaderLimitBytes)), false);
      return;
    }
    if (ec) {
      on_read(ec);
      return;
    }
    const auto& head = parser_->get();
    const auto field = [&](auto name) -> std::optional<std::string_view> {
      const auto it = head.find(name);
      if (it == head.end()) return std::nullopt;
      return std::string_view(it->value().data(), it->value().size());
    };
    RequestHead checked;
    checked.method = std::string_view(head.method_string().data(), head.method_string().size());
    checked.host = field(http::field::host);
    checked.origin = field(http::field::origin);
    checked.client = field("X-Palpate-Client");
    checked.content_type = field(http::field::content_type);
    checked.has_body = parser_->chunked() || parser_->content_length().value_or(0) > 0;
    checked.websocket_upgrade = websocket::is_upgrade(head);
    if (const auto refused = shared_.guard.check(checked)) {
      send(json_error(refused->status, refused->message), false);
      return;
    }
    if (parser_->is_done()) {
      on_read({});
      return;
    }
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code e, std::size_t) { self->on_read(e); });
  }

  void on_read(beast::error_code ec) {
    if (ec == http::error::body_limit) {
      ApiResponse r{
          413,
          "application/json",
          fmt::format(R"({{"error":"request body larger than {} bytes"}})", shared_.options.body_limit_bytes),
          {}};
      send(std::move(r), false);
      return;
    }
    if (ec) {
      // A client that went away, a timeout or a malformed request: the connection ends.
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
      return;
    }
    http::request<http::string_body> request = parser_->release();
    ApiRequest api_request;
    api_request.method = std::string(request.method_string());
    api_request.target = std::string(request.target());
    api_request.authorization = std::string(request[http::field::authorization]);
    api_request.cookie = std::string(request[http::field::cookie]);
    api_request.client = std::string(request["X-Palpate-Client"]);
    api_request.remote_address = remote_address_;

    if (websocket::is_upgrade(request)) {
      const std::string path = api_request.target.substr(0, api_request.target.find('?'));
      if (path != "/api/live") {
        send({404, "application/json", R"({"error":"the live events are at /api/live"})", {}}, false);
        return;
      }
      if (auto refused = shared_.api.admit(api_request)) {
        send(std::move(*refused), false);
        return;
      }
      stream_.expires_never();
      tcp::socket socket = stream_.release_socket();
      beast::error_code ignored;  // a socket that refuses the size keeps the kernel's
      socket.set_option(net::socket_base::send_buffer_size(shared_.options.live_send_buffer_bytes), ignored);
      std::make_shared<WsSession>(std::move(socket), shared_, std::move(slot_))->accept(request);
      return;
    }
    api_request.body = std::move(request.body());
    send(shared_.api.handle(api_request), request.keep_alive());
  }

  void send(ApiResponse r, bool keep_alive) {
    auto response =
        std::make_shared<http::response<http::string_body>>(static_cast<http::status>(r.status), 11);
    response->set(http::field::server, "palpate");
    response->set(http::field::content_type, r.content_type);
    response->set("X-Content-Type-Options", "nosniff");
    for (const auto& [name, value] : r.headers) response->set(name, value);
    response->body() = std::move(r.body);
    response->keep_alive(keep_alive);
    response->prepare_payload();
    stream_.expires_after(kRequestTimeout);
    http::async_write(stream_, *response,
                      [self = shared_from_this(), response, keep_alive](beast::error_code ec, std::size_t) {
                        if (ec) return;
                        if (!keep_alive) {
                          self->close_after_draining();
                          return;
                        }
                        self->read();
                      });
  }

  // Ends the connection after the answer: what the client still sends (the rest of a body too
  // large to read) is read and discarded for a while first, since closing a socket with unread
  // data resets the connection, and the client might lose the answer.
  void close_after_draining() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    stream_.expires_after(std::chrono::seconds(5));
    drain_.resize(std::size_t{16} * 1024);
    stream_.async_read_some(net::buffer(drain_),
                            [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                              self->drained_ += n;
                              if (ec || self->drained_ > kDrainLimitBytes)
                                return;  // the socket closes with the session
                              self->close_after_draining();
                            });
  }

  static constexpr std::size_t kDrainLimitBytes = std::size_t{8} * 1024 * 1024;
  beast::tcp_stream stream_;
  Shared shared_;
  beast::flat_buffer buffer_;
  std::vector<char> drain_;
  std::size_t drained_ = 0;
  std::optional<http::request_parser<http::string_body>> parser_;
  SlotPtr slot_;
  std::string remote_address_;
};

// A connection over the cap: told so in a line it may never read (the socket is not waited
// on), and closed.
void refuse_over_cap(tcp::socket socket) {
  static const std::string kAnswer = [] {
    const std::string body = R"({"error":"too many open connections to this console: try again"})";
    return fmt::format(
        "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nContent-Length: {}\r\n"
        "Retry-After: 1\r\nConnection: close\r\n\r\n{}",
        body.size(), body);
  }();
  beast::error_code ignored;
  socket.non_blocking(true, ignored);
  socket.write_some(net::buffer(kAnswer), ignored);
  socket.shutdown(tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
}

}  // namespace

ListenAddress parse_listen_address(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size())
    throw std::invalid_argument(fmt::format("--listen: '{}' is not HOST:PORT (e.g. 127.0.0.1:8080)", text));
  std::string host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const std::string port_text = text.substr(colon + 1);
  if (port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(port_text) > 65535)
    throw std::invalid_argument(fmt::format("--listen: '{}' is not a port number (0 to 65535)", port_text));
  boost::system::error_code ec;
  net::ip::make_address(host, ec);
  if (ec) throw std::invalid_argument(fmt::format("--listen: '{}' is not an IP address", host));
  return {host, static_cast<std::uint16_t>(std::stoi(port_text))};
}

bool is_loopback_host(const std::string& host) {
  boost::system::error_code ec;
  const auto address = net::ip::make_address(host, ec);
  return !ec && address.is_loopback();
}

struct Server::Impl {
  explicit Impl(ServerOptions o)
      : options(std::move(o)),
        host_names(served_host_names(options.listen.host, options.allowed_hosts)),
        slots(options.max_connections > 0 ? options.max_connections : default_max_connections()),
        controller(options.db_path, options.software_version, hub, options.rig_config_path,
                   options.configs_dir ? ConfigFolder(*options.configs_dir) : ConfigFolder()),
        api(options.db_path, options.token, controller, lease, renders,
            options.configs_dir ? ConfigFolder(*options.configs_dir) : ConfigFolder(), options.auth_clock),
        acceptor(io),
        accept_timer(io),
        flush_timer(io) {
    const tcp::endpoint endpoint(net::ip::make_address(options.listen.host), options.listen.port);
    acceptor.open(endpoint.protocol());
    acceptor.set_option(net::socket_base::reuse_address(true));
    acceptor.bind(endpoint);
    acceptor.listen(net::socket_base::max_listen_connections);
    bound_port = acceptor.local_endpoint().port();
    guard.emplace(host_names, bound_port);
    accept();
    schedule_flush();
    for (int i = 0; i < 2; ++i) threads.emplace_back([this] { io.run(); });
  }

  ~Impl() { shutdown(); }

  void shutdown() {
    if (stopped.exchange(true)) return;
    net::post(io, [this] {
      beast::error_code ignored;
      acceptor.close(ignored);
      accept_timer.cancel();
      flush_timer.cancel();
    });
    io.stop();
    for (auto& t : threads) t.join();
    hub.clear();
  }

  void accept() {
    acceptor.async_accept(net::make_strand(io), [this](beast::error_code ec, tcp::socket socket) {
      if (ec == net::error::operation_aborted) return;
      if (ec && ec != net::error::connection_aborted) {
        // Out of descriptors (or another failure that would recur at once): the pending
        // connections wait in the backlog until a timer, longer each time, tries again.
        accept_timer.expires_after(backoff.next());
        accept_timer.async_wait([this](beast::error_code e) {
          if (!e) accept();
        });
        return;
      }
      if (!ec) {
        backoff.reset();
        if (SlotPtr slot = slots.try_take()) {
          std::make_shared<HttpSession>(std::move(socket), Shared{api, hub, options, *guard}, std::move(slot))
              ->read();
        } else {
          refuse_over_cap(std::move(socket));
        }
      }
      accept();
    });
  }

  void schedule_flush() {
    flush_timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(options.live_period_s)));
    flush_timer.async_wait([this](beast::error_code ec) {
      if (ec) return;
      hub.flush();
      schedule_flush();
    });
  }

  ServerOptions options;
  std::vector<std::string> host_names;
  ConnectionSlots slots;
  AcceptBackoff backoff;              // on the acceptor's handlers only, which run one at a time
  std::optional<RequestGuard> guard;  // once the port is bound
  LiveHub hub;
  ControlLease lease;
  ScanController controller;
  RenderCaches renders;  // the scans' images the API renders, kept across its requests
  Api api;
  net::io_context io;
  tcp::acceptor acceptor;
  net::steady_timer accept_timer;
  net::steady_timer flush_timer;
  std::vector<std::thread> threads;
  std::atomic<bool> stopped{false};
  std::uint16_t bound_port = 0;
};

Server::Server(ServerOptions options) {
  if (!is_loopback_host(options.listen.host) && options.token.empty()) {
    throw std::invalid_argument(
        fmt::format("--listen {}: a console reachable from other computers needs a token (--token or "
                    "PALPATE_TOKEN)",
                    options.listen.host));
  }
  if (!options.token.empty()) {
    if (const auto weakness = token_weakness(options.token))
      throw std::invalid_argument(fmt::format("--token: the token {}", *weakness));
  }
  impl_ = std::make_unique<Impl>(std::move(options));
}

Server::~Server() = default;

std::uint16_t Server::port() const { return impl_->bound_port; }

std::string Server::url() const {
  const std::string& host = impl_->options.listen.host;
  const bool v6 = host.find(':') != std::string::npos;
  return fmt::format("http://{}{}{}:{}/", v6 ? "[" : "", host, v6 ? "]" : "", port());
}

void Server::wait(const std::atomic<bool>& stop) const {
  while (!stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

void Server::stop() { impl_->shutdown(); }

}  // namespace palp::console

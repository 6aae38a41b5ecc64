#pragma once
// A small blocking HTTP and WebSocket client for the console tests (Boost.Beast), talking to a
// server on the loopback interface.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <utility>  // before Boost.Asio, whose awaitable.hpp uses std::exchange without it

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

namespace palp::console::testing {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

struct Reply {
  int status = 0;
  std::string body;
  std::map<std::string, std::string> headers;
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? std::string() : it->second;
  }
};

struct RequestOptions {
  std::string body;
  std::string content_type = "application/toml";  // empty: none sent
  std::string authorization;
  std::string cookie;
  std::string client = "test-client";                        // the X-Palpate-Client header; empty: none sent
  std::string host = "127.0.0.1";                            // the Host header
  std::string origin;                                        // empty: none sent
  std::vector<std::pair<std::string, std::string>> headers;  // more, as sent
};

inline RequestOptions as_client(std::string client) {
  RequestOptions o;
  o.client = std::move(client);
  return o;
}
inline RequestOptions with_authorization(std::string authorization) {
  RequestOptions o;
  o.authorization = std::move(authorization);
  return o;
}
inline RequestOptions with_cookie(std::string cookie) {
  RequestOptions o;
  o.cookie = std::move(cookie);
  return o;
}

inline Reply request(std::uint16_t port, http::verb method, const std::string& target,
                     const RequestOptions& o = {}) {
  net::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  stream.expires_after(std::chrono::seconds(60));
  http::request<http::string_body> req(method, target, 11);
  req.set(http::field::host, o.host);
  if (!o.authorization.empty()) req.set(http::field::authorization, o.authorization);
  if (!o.cookie.empty()) req.set(http::field::cookie, o.cookie);
  if (!o.client.empty()) req.set("X-Palpate-Client", o.client);
  if (!o.origin.empty()) req.set(http::field::origin, o.origin);
  for (const auto& [name, value] : o.headers) req.set(name, value);
  if (method != http::verb::get && method != http::verb::head) {
    if (!o.content_type.empty()) req.set(http::field::content_type, o.content_type);
    req.body() = o.body;
    req.prepare_payload();
  }
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(64 * 1024 * 1024);
  http::read(stream, buffer, parser);
  auto res = parser.release();
  Reply reply;
  reply.status = static_cast<int>(res.result_int());
  reply.body = res.body();
  for (const auto& field : res) reply.headers[std::string(field.name_string())] = std::string(field.value());
  beast::error_code ignored;
  stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
  return reply;
}

inline Reply get(std::uint16_t port, const std::string& target, const RequestOptions& o = {}) {
  return request(port, http::verb::get, target, o);
}
inline Reply post(std::uint16_t port, const std::string& target, const std::string& body,
                  RequestOptions o = {}) {
  o.body = body;
  return request(port, http::verb::post, target, o);
}

// The status of a WebSocket upgrade of /api/live sent with these Host and Origin headers (and
// an Authorization, if not empty): 101 when the console takes it.
inline int live_upgrade_status(std::uint16_t port, const std::string& host, const std::string& origin,
                               const std::string& authorization = {}) {
  net::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  stream.expires_after(std::chrono::seconds(60));
  http::request<http::empty_body> req(http::verb::get, "/api/live", 11);
  req.set(http::field::host, host);
  req.set(http::field::upgrade, "websocket");
  req.set(http::field::connection, "Upgrade");
  req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  req.set(http::field::sec_websocket_version, "13");
  if (!origin.empty()) req.set(http::field::origin, origin);
  if (!authorization.empty()) req.set(http::field::authorization, authorization);
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response_parser<http::empty_body> parser;
  http::read_header(stream, buffer, parser);
  return static_cast<int>(parser.get().result_int());
}

// A WebSocket client of /api/live.
class LiveSocket {
 public:
  // receive_buffer_bytes > 0: the socket's receive buffer (SO_RCVBUF) set that small before it
  // connects, for a client that stops reading and has the server's data back up at once.
  explicit LiveSocket(std::uint16_t port, const std::string& authorization = {}, int receive_buffer_bytes = 0)
      : ws_(io_) {
    if (receive_buffer_bytes > 0) {
      auto& socket = beast::get_lowest_layer(ws_).socket();
      socket.open(tcp::v4());
      socket.set_option(net::socket_base::receive_buffer_size(receive_buffer_bytes));
    }
    beast::get_lowest_layer(ws_).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    ws_.set_option(websocket::stream_base::decorator([authorization](websocket::request_type& req) {
      if (!authorization.empty()) req.set(http::field::authorization, authorization);
    }));
    ws_.handshake("127.0.0.1", "/api/live");
  }
  // The next message, or nothing within `timeout` (or once the connection is gone).
  std::optional<std::string> read(std::chrono::milliseconds timeout) {
    beast::error_code ec;
    return read(timeout, ec);
  }
  // The same, telling why nothing came: beast::error::timeout, or the connection's end.
  // Asynchronous underneath: the stream's expiry applies to asynchronous operations only.
  std::optional<std::string> read(std::chrono::milliseconds timeout, beast::error_code& ec) {
    beast::get_lowest_layer(ws_).expires_after(timeout);
    beast::flat_buffer buffer;
    ws_.async_read(buffer, [&ec](beast::error_code e, std::size_t) { ec = e; });
    io_.restart();
    io_.run();
    beast::get_lowest_layer(ws_).expires_never();
    if (ec) return std::nullopt;
    return beast::buffers_to_string(buffer.data());
  }

 private:
  net::io_context io_;
  websocket::stream<beast::tcp_stream> ws_;
};

}  // namespace palp::console::testing

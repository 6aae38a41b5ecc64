#pragma once
// The operator console: an HTTP and WebSocket server in the process that runs the scans.
// It serves the page (compiled in), the read-only API over the scan database, the scan
// control API (start, pause, resume, stop) and the rig's (jog, home, unlock, emergency stop),
// and pushes live events on the WebSocket /api/live. docs/api.md lists the API.
//
// Security (docs/console-security.md): it binds the loopback address unless told otherwise,
// and any other address needs a token of at least 16 characters; with a token every request
// needs it (Authorization: Bearer, or the cookie that /login?token= sets), and wrong tokens are
// rate-limited per client address. Every request names a served Host; a state-changing one
// carries X-Palpate-Client, no foreign Origin, and a TOML or JSON body (request_guard.hpp).
// Connections are capped, request bodies and headers limited, and no path names a file.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace palp::console {

struct ListenAddress {
  std::string host = "127.0.0.1";
  std::uint16_t port = 8080;  // 0: a free port the OS picks
};

// "HOST:PORT" (IPv4) or "[V6]:PORT". Throws std::invalid_argument naming --listen.
ListenAddress parse_listen_address(const std::string& text);

// 127.0.0.0/8 or ::1.
bool is_loopback_host(const std::string& host);

struct ServerOptions {
  std::string db_path = "palpate.db";
  ListenAddress listen;
  std::string token;  // empty: no token (loopback only); otherwise console_token.hpp's rules
  // Host names the console answers to beyond its listen address (--allow-host).
  std::vector<std::string> allowed_hosts;
  // Open connections at most (HTTP and WebSocket); 0: default_max_connections().
  std::size_t max_connections = 0;
  // The clock of the wrong-token back-off (tests step it).
  std::function<std::chrono::steady_clock::time_point()> auth_clock = &std::chrono::steady_clock::now;
  // Devices of this scan configuration are opened at start for the rig panel; without it the
  // rig is the one of the last scan started here.
  std::optional<std::string> rig_config_path;
  // The folder whose *.toml files the page offers to pick (GET /api/configs); none: paste only.
  std::optional<std::string> configs_dir;
  std::string software_version = "unknown";
  std::size_t body_limit_bytes = std::size_t{256} * 1024;  // larger request bodies get 413
  std::size_t live_queue_messages = 64;                    // a WebSocket client this far behind is dropped
  // The kernel's send buffer of each WebSocket (SO_SNDBUF): small, so that a client that stops
  // reading backs up into its queue, and is dropped, within seconds rather than once megabytes
  // of socket buffer have filled. Far above what the live events need per round trip.
  int live_send_buffer_bytes = 16 * 1024;
  double live_period_s = 0.25;  // live events are pushed at most this often
};

class Server {
 public:
  // Checks the options (a non-loopback address without a token, or a weak token, throws
  // std::invalid_argument naming --token; a bad allowed host names --allow-host), binds the address (std::system_error if taken) and starts serving on
  // background threads.
  explicit Server(ServerOptions options);
  // Stops: a running scan is stopped (its tip retracted, the scan left interrupted), the
  // connections are closed, the threads joined.
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const;
  // http://HOST:PORT/
  std::string url() const;
  // Blocks until `stop` becomes true (a signal handler's flag), polling it.
  void wait(const std::atomic<bool>& stop) const;
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palp::console

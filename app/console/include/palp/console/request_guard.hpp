#pragma once
// The checks a request passes before anything reads its body or its token: the browser's own
// model of who may talk to a local server.
//   - Host: the name the client used must be one this console serves (its listen address, the
//     loopback names for a loopback bind, or a name the operator allowed). A page on
//     evil.example whose name was rebound to 127.0.0.1 sends `Host: evil.example`.
//   - Origin: a state-changing request or a WebSocket upgrade that names a foreign origin (a
//     page of another site, or of another port of this host) is refused.
//   - X-Palpate-Client: every state-changing request carries it. A form cannot send a custom
//     header and a no-cors fetch drops it; a cors fetch with it needs a preflight that this
//     console never grants.
//   - Content-Type: a body is TOML or JSON, never the text/plain or form types a form sends.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace palp::console {

// What the guard reads of a request: its method and headers as sent.
struct RequestHead {
  std::string_view method;  // "GET", "POST", ...
  std::optional<std::string_view> host;
  std::optional<std::string_view> origin;
  std::optional<std::string_view> client;  // X-Palpate-Client
  std::optional<std::string_view> content_type;
  bool has_body = false;
  bool websocket_upgrade = false;
};

struct Refusal {
  int status = 403;
  std::string message;
};

// "example.org" as a Host or --allow-host name is compared lower-case; an IPv6 address
// without its brackets.
std::string normalized_host_name(std::string_view name);

// The names a console bound to `listen_host` answers to: for a loopback address 127.0.0.1,
// localhost and ::1 (and the address itself); for a wildcard (0.0.0.0, ::) those and every
// address of this computer's interfaces; otherwise the address. Then `allowed` (--allow-host),
// each checked: throws std::invalid_argument naming --allow-host for a name that is not a host
// name or an IP address.
std::vector<std::string> served_host_names(const std::string& listen_host,
                                           const std::vector<std::string>& allowed);

class RequestGuard {
 public:
  // `host_names` as served_host_names gives them; `port` the bound port (an Origin names it).
  RequestGuard(std::vector<std::string> host_names, std::uint16_t port);

  // nullopt: the request may go on to the API; otherwise its answer (403 or 415).
  std::optional<Refusal> check(const RequestHead& head) const;

  const std::vector<std::string>& host_names() const { return host_names_; }

 private:
  std::optional<Refusal> check_host(std::optional<std::string_view> host) const;
  std::optional<Refusal> check_origin(std::string_view origin) const;
  bool serves(std::string_view name) const;

  std::vector<std::string> host_names_;
  std::uint16_t port_;
};

// Anything but GET and HEAD (an OPTIONS preflight too: this console grants none).
bool changes_state(std::string_view method);

}  // namespace palp::console

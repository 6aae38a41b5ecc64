#include "palp/console/request_guard.hpp"

#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <stdexcept>

#include <utility>  // before Boost.Asio, whose awaitable.hpp uses std::exchange without it

#include <fmt/format.h>
#include <boost/asio/ip/address.hpp>

namespace palp::console {
namespace {

namespace ip = boost::asio::ip;

bool is_ip_address(const std::string& text) {
  boost::system::error_code ec;
  ip::make_address(text, ec);
  return !ec;
}

// Letters, digits, '-' and '.' in labels that neither start nor end with '-' (a DNS name).
bool is_dns_name(std::string_view name) {
  if (name.empty() || name.size() > 253 || name.front() == '.' || name.back() == '.') return false;
  std::size_t label = 0;
  char previous = '.';
  for (const char c : name) {
    if (c == '.') {
      if (label == 0 || previous == '-') return false;
      label = 0;
    } else if (std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-') {
      if (c == '-' && label == 0) return false;
      if (++label > 63) return false;
    } else {
      return false;
    }
    previous = c;
  }
  return previous != '-';
}

bool is_port(std::string_view text) {
  return !text.empty() && text.size() <= 5 &&
         std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
         std::stoi(std::string(text)) <= 65535;
}

struct HostAndPort {
  std::string name;  // normalized
  std::optional<std::uint16_t> port;
};

// "name", "name:port", "[v6]" or "[v6]:port"; nullopt for anything else.
std::optional<HostAndPort> parse_host_and_port(std::string_view text) {
  std::string_view name = text;
  std::string_view port;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    name = text.substr(1, close - 1);
    const std::string_view rest = text.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return std::nullopt;
      port = rest.substr(1);
      if (!is_port(port)) return std::nullopt;
    }
    if (name.find(':') == std::string_view::npos || !is_ip_address(std::string(name))) return std::nullopt;
  } else {
    const auto colon = text.find(':');
    if (colon != std::string_view::npos) {
      name = text.substr(0, colon);
      port = text.substr(colon + 1);
      if (!is_port(port)) return std::nullopt;
    }
    if (!is_dns_name(name)) return std::nullopt;
  }
  HostAndPort out{normalized_host_name(name), std::nullopt};
  if (!port.empty()) out.port = static_cast<std::uint16_t>(std::stoi(std::string(port)));
  return out;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// The addresses of this computer's interfaces, for a console bound to a wildcard address.
std::vector<std::string> interface_addresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return out;
  const std::unique_ptr<ifaddrs, decltype(&::freeifaddrs)> owner(list, &::freeifaddrs);
  for (const ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (a->ifa_addr == nullptr) continue;
    if (a->ifa_addr->sa_family == AF_INET) {
      ip::address_v4::bytes_type bytes{};
      const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);  // NOLINT: the C API's type
      std::copy_n(reinterpret_cast<const unsigned char*>(&in->sin_addr), bytes.size(), bytes.begin());
      out.push_back(ip::address_v4(bytes).to_string());
    } else if (a->ifa_addr->sa_family == AF_INET6) {
      ip::address_v6::bytes_type bytes{};
      const auto* in6 = reinterpret_cast<const sockaddr_in6*>(a->ifa_addr);  // NOLINT: the C API's type
      std::copy_n(reinterpret_cast<const unsigned char*>(&in6->sin6_addr), bytes.size(), bytes.begin());
      const ip::address_v6 v6(bytes);
      if (!v6.is_link_local()) out.push_back(v6.to_string());  // a browser cannot name a scope id
    }
  }
  return out;
}

}  // namespace

std::string normalized_host_name(std::string_view name) {
  if (name.size() > 2 && name.front() == '[' && name.back() == ']') name = name.substr(1, name.size() - 2);
  std::string out(name);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  boost::system::error_code ec;
  const auto address = ip::make_address(out, ec);
  return ec ? out : address.to_string();  // one spelling per IPv6 address
}

std::vector<std::string> served_host_names(const std::string& listen_host,
                                           const std::vector<std::string>& allowed) {
  std::vector<std::string> names;
  const auto add = [&](const std::string& name) {
    const std::string n = normalized_host_name(name);
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  };
  boost::system::error_code ec;
  const auto address = ip::make_address(listen_host, ec);
  if (ec) throw std::invalid_argument(fmt::format("--listen: '{}' is not an IP address", listen_host));
  if (address.is_loopback() || address.is_unspecified()) {
    for (const char* n : {"127.0.0.1", "localhost", "::1"}) add(n);
  }
  if (address.is_unspecified()) {
    for (const auto& a : interface_addresses()) add(a);
  } else {
    add(listen_host);
  }
  for (const auto& name : allowed) {
    const std::string n = normalized_host_name(name);
    if (!is_ip_address(n) && !is_dns_name(n))
      throw std::invalid_argument(fmt::format(
          "--allow-host: '{}' is not a host name or an IP address (give the name only, no port)", name));
    add(n);
  }
  return names;
}

bool changes_state(std::string_view method) { return method != "GET" && method != "HEAD"; }

RequestGuard::RequestGuard(std::vector<std::string> host_names, std::uint16_t port)
    : host_names_(std::move(host_names)), port_(port) {}

bool RequestGuard::serves(std::string_view name) const {
  return std::find(host_names_.begin(), host_names_.end(), name) != host_names_.end();
}

std::optional<Refusal> RequestGuard::check(const RequestHead& head) const {
  if (auto refused = check_host(head.host)) return refused;
  const bool control = changes_state(head.method);
  if ((control || head.websocket_upgrade) && head.origin) {
    if (auto refused = check_origin(*head.origin)) return refused;
  }
  if (control && (!head.client || head.client->empty())) {
    return Refusal{403, fmt::format("{} needs the X-Palpate-Client header (the console's page sends it; a "
                                    "form or another site's page cannot)",
                                    head.method)};
  }
  if (head.has_body) {
    if (!head.content_type) {
      return Refusal{415, "a request body needs Content-Type application/toml or application/json, got none"};
    }
    std::string media(head.content_type->substr(0, head.content_type->find(';')));
    media.erase(media.find_last_not_of(" \t") + 1);
    media.erase(0, media.find_first_not_of(" \t"));
    std::transform(media.begin(), media.end(), media.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (media != "application/toml" && media != "application/json") {
      return Refusal{415, fmt::format("Content-Type: '{}' is not application/toml or application/json",
                                      *head.content_type)};
    }
  }
  return std::nullopt;
}

std::optional<Refusal> RequestGuard::check_host(std::optional<std::string_view> host) const {
  if (!host || host->empty()) return Refusal{403, "the request has no Host header"};
  const auto parsed = parse_host_and_port(*host);
  if (!parsed || !serves(parsed->name)) {
    return Refusal{403, fmt::format("Host '{}' is not a name this console serves ({}); to allow it, start "
                                    "palpate serve with --allow-host NAME",
                                    *host, joined(host_names_))};
  }
  return std::nullopt;
}

std::optional<Refusal> RequestGuard::check_origin(std::string_view origin) const {
  constexpr std::string_view kScheme = "http://";
  const auto foreign = [&] {
    return Refusal{403, fmt::format("Origin '{}' is not this console's (http://HOST:{}): a page of another "
                                    "site or port may not control it",
                                    origin, port_)};
  };
  if (origin.size() <= kScheme.size() || origin.substr(0, kScheme.size()) != kScheme) return foreign();
  const auto parsed = parse_host_and_port(origin.substr(kScheme.size()));
  if (!parsed || !serves(parsed->name) || parsed->port.value_or(80) != port_) return foreign();
  return std::nullopt;
}

}  // namespace palp::console

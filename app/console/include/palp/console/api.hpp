#pragma once
// The console's requests and answers, apart from the network: the HTTP server hands each
// request here (api.cpp's route table routes it), so every rule (token, ids, limits, control)
// is checked in one place. Paths select built-in assets or database records; none names a file.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "palp/console/auth_throttle.hpp"
#include "palp/console/config_folder.hpp"
#include "palp/console/control_lease.hpp"
#include "palp/console/render_cache.hpp"
#include "palp/console/route_table.hpp"
#include "palp/console/scan_controller.hpp"

namespace palp::console {

struct ApiRequest {
  std::string method;  // "GET", "POST", ...
  std::string target;  // path and query, as sent
  std::string body;
  std::string authorization;   // the Authorization header
  std::string cookie;          // the Cookie header
  std::string client;          // the X-Palpate-Client header (the page's random id)
  std::string remote_address;  // the client's IP address (failed token attempts are counted by it)
};

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

// The built-in page files, by path ("/index.html", "/console.js", ...).
const std::map<std::string, std::string_view, std::less<>>& embedded_assets();

class Api {
 public:
  // `renders`: the server's images of the scans, kept across requests.
  Api(std::string db_path, std::string token, ScanController& controller, ControlLease& lease,
      RenderCaches& renders, ConfigFolder configs = {}, AuthThrottle::Now now = &AuthThrottle::Clock::now);
  // The routes' handlers hold this Api.
  Api(const Api&) = delete;
  Api& operator=(const Api&) = delete;

  // With a token: the Authorization bearer or the palpate_token cookie carries it.
  bool authorized(const ApiRequest& request) const;
  // nullopt when the request may be served; otherwise its answer: 401 without the token (a
  // wrong one counted against the client's address), 429 while that address must wait.
  std::optional<ApiResponse> admit(const ApiRequest& request);
  ApiResponse handle(const ApiRequest& request);

 private:
  struct Call;  // one request on its route: the request, its path, query and path parameters
  struct Route {
    bool needs_control = false;  // only the client holding the control lease (claimed on the way)
    std::function<ApiResponse(const Call&)> serve;
  };
  void add_routes();

  std::string db_path_;
  std::string token_;
  ScanController& controller_;
  ControlLease& lease_;
  ConfigFolder configs_;
  AuthThrottle throttle_;
  RenderCaches& renders_;
  RouteTable<Route> routes_;
};

// "a%20b" -> "a b"; invalid escapes are kept as they are.
std::string percent_decode(const std::string& text);

}  // namespace palp::console

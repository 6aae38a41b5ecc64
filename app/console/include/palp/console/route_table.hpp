#pragma once
// The console API's routes: a method and a path pattern each, tried in the order they were
// added, the first that matches serving the request (api.cpp's table).
//
// A pattern is segments between '/': a literal ("scans") matches itself, "{name}" any one
// segment (its text, not decoded, is the parameter `name`), and a last "{name...}" the rest of
// the path, none or more segments. Paths are split the same way, empty segments dropped, so
// "/api//rig/" is "/api/rig". A method no route has is 405; a path no route of the method
// matches is 404 (so GET on a POST-only path is 404, not 405, as the API has always answered).

#include <cstddef>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace palp::console {

// The path's segments between '/', empty ones dropped.
std::vector<std::string> split_path(std::string_view path);

// What a matched pattern took from the path.
struct PathParams {
  std::map<std::string, std::string, std::less<>> named;  // {name}: its segment
  std::vector<std::string> rest;                          // {name...}: the segments it took

  // The segment `name` took; throws std::out_of_range when the pattern has no such parameter.
  const std::string& operator[](std::string_view name) const;
};

class PathPattern {
 public:
  // Throws std::invalid_argument for an empty segment name, a "{" without "}" or a "{rest...}"
  // before the last segment.
  explicit PathPattern(std::string_view pattern);

  std::optional<PathParams> match(const std::vector<std::string>& segments) const;
  const std::string& text() const { return text_; }

 private:
  struct Segment {
    std::string text;  // the literal, or the parameter's name
    bool parameter = false;
  };
  std::string text_;
  std::vector<Segment> segments_;
  std::optional<std::string> rest_;  // the trailing {name...}
};

enum class RouteOutcome {
  kMatched,
  kNoPath,    // 404: no route of this method matches the path
  kNoMethod,  // 405: no route has this method
};

template <typename Handler>
class RouteTable {
 public:
  struct Match {
    RouteOutcome outcome = RouteOutcome::kNoPath;
    const Handler* handler = nullptr;  // with kMatched
    PathParams params;
  };

  RouteTable& add(std::string method, std::string_view pattern, Handler handler) {
    routes_.push_back({std::move(method), PathPattern(pattern), std::move(handler)});
    return *this;
  }

  Match match(std::string_view method, std::string_view path) const {
    const std::vector<std::string> segments = split_path(path);
    bool method_known = false;
    for (const Route& route : routes_) {
      if (route.method != method) continue;
      method_known = true;
      if (auto params = route.pattern.match(segments))
        return {RouteOutcome::kMatched, &route.handler, std::move(*params)};
    }
    return {method_known ? RouteOutcome::kNoPath : RouteOutcome::kNoMethod, nullptr, {}};
  }

  std::size_t size() const { return routes_.size(); }

 private:
  struct Route {
    std::string method;
    PathPattern pattern;
    Handler handler;
  };
  std::vector<Route> routes_;
};

}  // namespace palp::console

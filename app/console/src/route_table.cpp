#include "palp/console/route_table.hpp"

#include <fmt/format.h>

namespace palp::console {

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t slash = path.find('/', start);
    const std::size_t end = slash == std::string_view::npos ? path.size() : slash;
    if (end > start) parts.emplace_back(path.substr(start, end - start));
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return parts;
}

const std::string& PathParams::operator[](std::string_view name) const {
  const auto it = named.find(name);
  if (it == named.end()) throw std::out_of_range(fmt::format("no path parameter '{}'", name));
  return it->second;
}

PathPattern::PathPattern(std::string_view pattern) : text_(pattern) {
  const std::vector<std::string> parts = split_path(pattern);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    if (part.front() != '{') {
      if (part.find_first_of("{}") != std::string::npos)
        throw std::invalid_argument(
            fmt::format("route '{}': '{}' mixes a literal and a parameter", text_, part));
      segments_.push_back({part, false});
      continue;
    }
    if (part.back() != '}')
      throw std::invalid_argument(fmt::format("route '{}': '{}' has no closing brace", text_, part));
    std::string name = part.substr(1, part.size() - 2);
    const bool rest = name.size() > 3 && name.ends_with("...");
    if (rest) name.resize(name.size() - 3);
    if (name.empty() || name.find_first_of("{}./") != std::string::npos)
      throw std::invalid_argument(fmt::format("route '{}': '{}' is no parameter name", text_, part));
    if (rest) {
      if (i + 1 != parts.size())
        throw std::invalid_argument(fmt::format("route '{}': '{}' must be the last segment", text_, part));
      rest_ = std::move(name);
    } else {
      segments_.push_back({std::move(name), true});
    }
  }
}

std::optional<PathParams> PathPattern::match(const std::vector<std::string>& segments) const {
  if (segments.size() < segments_.size()) return std::nullopt;
  if (!rest_ && segments.size() != segments_.size()) return std::nullopt;
  PathParams params;
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const Segment& s = segments_[i];
    if (!s.parameter) {
      if (segments[i] != s.text) return std::nullopt;
      continue;
    }
    params.named.emplace(s.text, segments[i]);
  }
  if (rest_)
    params.rest.assign(segments.begin() + static_cast<std::ptrdiff_t>(segments_.size()), segments.end());
  return params;
}

}  // namespace palp::console

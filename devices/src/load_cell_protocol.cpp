#include "palp/devices/load_cell_protocol.hpp"

#include <charconv>
#include <cstdlib>

namespace palp::devices {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool parse_count(std::string_view s, std::int32_t& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end;
}

}  // namespace

LoadCellLine parse_load_cell_line(std::string_view line) {
  LoadCellLine out;
  const std::string_view t = trim(line);
  out.text = t;
  if (!t.empty() && t.front() == '#') {
    out.kind = LoadCellLineKind::kInfo;
    out.text = trim(t.substr(1));
    return out;
  }
  std::size_t start = 0;
  for (int i = 0; i < 3; ++i) {
    const auto comma = t.find(',', start);
    if ((i < 2) != (comma != std::string_view::npos)) return out;  // kInvalid: wrong field count
    const std::string_view field = t.substr(start, i < 2 ? comma - start : std::string_view::npos);
    if (!parse_count(field, out.counts[static_cast<std::size_t>(i)])) return out;
    start = comma + 1;
  }
  out.kind = LoadCellLineKind::kReading;
  return out;
}

std::optional<double> parse_load_cell_rate_hz(std::string_view info) {
  const auto pos = info.find("rate=");
  if (pos == std::string_view::npos) return std::nullopt;
  std::string_view v = info.substr(pos + 5);
  v = v.substr(0, v.find(' '));
  double rate = 0;
  const char* end = v.data() + v.size();
  auto [p, ec] = std::from_chars(v.data(), end, rate);
  if (ec != std::errc() || p != end || !(rate > 0.0) || rate > 1e6) return std::nullopt;
  return rate;
}

std::string format_load_cell_line(const RawCounts& counts) {
  return std::to_string(counts[0]) + "," + std::to_string(counts[1]) + "," + std::to_string(counts[2]) +
         "\r\n";
}

}  // namespace palp::devices

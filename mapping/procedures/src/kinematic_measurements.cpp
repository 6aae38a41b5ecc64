#include "palp/mapping/procedures/kinematic_measurements.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "palp/config/config_file.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"

namespace palp::procedures {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double number(const std::string& cell, const std::string& where, const std::string& column) {
  if (cell.empty()) throw core::ConfigError(where, fmt::format("{} is empty", column));
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size() || errno == ERANGE || !std::isfinite(v)) {
    throw core::ConfigError(where,
                            fmt::format("{} must be a finite number in degrees, got '{}'", column, cell));
  }
  return v;
}

}  // namespace

std::vector<KinematicPoint> parse_kinematic_measurements(const std::string& text, const std::string& source) {
  std::stringstream in(text);
  std::string line;
  int number_of_line = 0;
  std::optional<std::vector<std::string>> header;
  int desired = -1, measured = -1, delta = -1;
  std::vector<KinematicPoint> points;
  while (std::getline(in, line)) {
    ++number_of_line;
    const std::string where = fmt::format("{}:{}", source, number_of_line);
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto row = cells(t);
    if (!header) {
      header = row;
      for (int i = 0; i < static_cast<int>(row.size()); ++i) {
        int* slot = row[i] == "desired_deg"    ? &desired
                    : row[i] == "measured_deg" ? &measured
                    : row[i] == "delta_deg"    ? &delta
                                               : nullptr;
        if (!slot) {
          throw core::ConfigError(where,
                                  fmt::format("unknown column '{}' (expected desired_deg, measured_deg and "
                                              "optionally delta_deg)",
                                              row[i]));
        }
        if (*slot >= 0) throw core::ConfigError(where, fmt::format("column '{}' appears twice", row[i]));
        *slot = i;
      }
      if (desired < 0 || measured < 0) {
        throw core::ConfigError(where, "the header must name the columns desired_deg and measured_deg");
      }
      continue;
    }
    if (row.size() != header->size()) {
      throw core::ConfigError(where, fmt::format("{} cells, the header has {}", row.size(), header->size()));
    }
    KinematicPoint p;
    p.desired_rad = core::deg_to_rad(number(row[static_cast<std::size_t>(desired)], where, "desired_deg"));
    p.actual_rad = core::deg_to_rad(number(row[static_cast<std::size_t>(measured)], where, "measured_deg"));
    if (delta >= 0)
      p.delta_rad = core::deg_to_rad(number(row[static_cast<std::size_t>(delta)], where, "delta_deg"));
    points.push_back(p);
  }
  if (!header) throw core::ConfigError(source, "no header row (desired_deg,measured_deg[,delta_deg])");
  if (points.size() < 3) {
    throw core::ConfigError(source, fmt::format("{} measured poses; at least 3 are needed", points.size()));
  }
  return points;
}

std::vector<KinematicPoint> load_kinematic_measurements(const std::filesystem::path& path) {
  return parse_kinematic_measurements(config::read_config_file(path, "measurements file"), path.string());
}

}  // namespace palp::procedures

#include "palp/devices/sim/fault_injection.hpp"

#include <stdexcept>

#include "palp/core/config_error.hpp"

namespace palp::devices::sim {

LinePattern::LinePattern(std::string pattern) : text_(std::move(pattern)) {
  try {
    regex_ = std::make_shared<const std::regex>(text_, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw std::invalid_argument("bad fault pattern '" + text_ + "': " + e.what());
  }
}

bool LinePattern::matches(std::string_view line) const {
  return regex_ && std::regex_search(line.begin(), line.end(), *regex_);
}

bool GrblFaults::any() const {
  return drop_after_lines != 0 || garbage_every_lines != 0 || response_delay.count() != 0 ||
         !silent_match.empty() || !error_match.empty() || alarm_on_move != 0 || !hold_match.empty() ||
         feed_override != 100 || rapid_override != 100;
}

bool LoadCellFaults::any() const {
  return drop_after_lines != 0 || garbage_every_lines != 0 || response_delay.count() != 0 ||
         silent_after_lines != 0 || stuck || saturated_channel != 0;
}

namespace {

using core::ConfigError;

std::string key_of(const std::string& prefix, std::string_view key) {
  return prefix + "." + std::string(key);
}

std::int64_t get_int(const toml::node& node, const std::string& key, std::int64_t lo, std::int64_t hi) {
  const auto v = node.value<std::int64_t>();
  if (!node.is_integer() || !v) throw ConfigError(key, "expected an integer");
  if (*v < lo || *v > hi) {
    throw ConfigError(
        key, "out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]: " + std::to_string(*v));
  }
  return *v;
}

double get_double(const toml::node& node, const std::string& key, double lo, double hi) {
  const auto v = node.value<double>();
  if (!(node.is_floating_point() || node.is_integer()) || !v) throw ConfigError(key, "expected a number");
  if (!(*v >= lo && *v <= hi)) throw ConfigError(key, "out of range: " + std::to_string(*v));
  return *v;
}

std::string get_string(const toml::node& node, const std::string& key) {
  const auto v = node.value<std::string>();
  if (!node.is_string() || !v) throw ConfigError(key, "expected a string");
  return *v;
}

bool get_bool(const toml::node& node, const std::string& key) {
  const auto v = node.value<bool>();
  if (!node.is_boolean() || !v) throw ConfigError(key, "expected true or false");
  return *v;
}

LinePattern get_pattern(const toml::node& node, const std::string& key) {
  try {
    return LinePattern(get_string(node, key));
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ConfigError(key, e.what());
  }
}

constexpr std::int64_t kMaxCount = 1'000'000'000;

// The keys every simulated device shares (connection drops, garbage, delays); true if
// `name` was one of them.
template <typename Faults>
bool read_stream_fault(std::string_view name, const toml::node& node, const std::string& key, Faults& f) {
  if (name == "drop_after_lines") {
    f.drop_after_lines = static_cast<std::size_t>(get_int(node, key, 0, kMaxCount));
  } else if (name == "garbage_every_lines") {
    f.garbage_every_lines = static_cast<std::size_t>(get_int(node, key, 0, kMaxCount));
  } else if (name == "garbage") {
    f.garbage = get_string(node, key);
  } else if (name == "response_delay_ms") {
    f.response_delay = std::chrono::milliseconds(get_int(node, key, 0, 600'000));
  } else {
    return false;
  }
  return true;
}

}  // namespace

GrblFaults grbl_faults_from_toml(const toml::table& table, const std::string& prefix) {
  GrblFaults f;
  for (const auto& [k, node] : table) {
    const std::string key = key_of(prefix, k.str());
    const std::string_view name = k.str();
    if (read_stream_fault(name, node, key, f)) continue;
    if (name == "silent_match") {
      f.silent_match = get_pattern(node, key);
    } else if (name == "silent_count") {
      f.silent_count = static_cast<std::size_t>(get_int(node, key, 0, kMaxCount));
    } else if (name == "error_match") {
      f.error_match = get_pattern(node, key);
    } else if (name == "error_code") {
      f.error_code = static_cast<int>(get_int(node, key, 1, 255));
    } else if (name == "error_count") {
      f.error_count = static_cast<std::size_t>(get_int(node, key, 0, kMaxCount));
    } else if (name == "alarm_on_move") {
      f.alarm_on_move = static_cast<std::size_t>(get_int(node, key, 0, kMaxCount));
    } else if (name == "alarm_code") {
      f.alarm_code = static_cast<int>(get_int(node, key, 1, 255));
    } else if (name == "alarm_fraction") {
      f.alarm_fraction = get_double(node, key, 0.0, 1.0);
    } else if (name == "hold_match") {
      f.hold_match = get_pattern(node, key);
    } else if (name == "hold_count") {
      f.hold_count = static_cast<std::size_t>(get_int(node, key, 1, kMaxCount));
    } else if (name == "hold_delay_ms") {
      f.hold_delay = std::chrono::milliseconds(get_int(node, key, 0, 3'600'000));
    } else if (name == "hold_release_ms") {
      f.hold_release = std::chrono::milliseconds(get_int(node, key, 0, 3'600'000));
    } else if (name == "feed_override") {
      f.feed_override = static_cast<int>(get_int(node, key, 10, 200));
    } else if (name == "rapid_override") {
      f.rapid_override = static_cast<int>(get_int(node, key, 25, 100));
      if (f.rapid_override != 25 && f.rapid_override != 50 && f.rapid_override != 100)
        throw ConfigError(key, "must be 25, 50 or 100");
    } else {
      throw ConfigError(key, "unknown key");
    }
  }
  return f;
}

LoadCellFaults load_cell_faults_from_toml(const toml::table& table, const std::string& prefix) {
  LoadCellFaults f;
  for (const auto& [k, node] : table) {
    const std::string key = key_of(prefix, k.str());
    const std::string_view name = k.str();
    if (read_stream_fault(name, node, key, f)) continue;
    if (name == "silent_after_lines") {
      f.silent_after_lines = static_cast<std::size_t>(get_int(node, key, 0, kMaxCount));
    } else if (name == "stuck") {
      f.stuck = get_bool(node, key);
    } else if (name == "saturated_channel") {
      f.saturated_channel = static_cast<int>(get_int(node, key, 0, 3));
    } else {
      throw ConfigError(key, "unknown key");
    }
  }
  return f;
}

FaultConfig fault_config_from_toml(const toml::table& table, const std::string& prefix) {
  FaultConfig config;
  for (const auto& [k, node] : table) {
    const std::string key = key_of(prefix, k.str());
    const auto* sub = node.as_table();
    if (!sub) throw ConfigError(key, "expected a table");
    if (k.str() == "stage") {
      config.stage = grbl_faults_from_toml(*sub, key);
    } else if (k.str() == "actuators") {
      config.actuators = grbl_faults_from_toml(*sub, key);
    } else if (k.str() == "loadcells") {
      config.loadcells = load_cell_faults_from_toml(*sub, key);
    } else {
      throw ConfigError(key, "unknown device (expected stage, actuators or loadcells)");
    }
  }
  return config;
}

GrblFaultState::Action GrblFaultState::on_line(GrblFaults& faults, std::string_view line) {
  if (faults.silent_match.matches(line)) {
    if (faults.silent_count != 0 && --faults.silent_count == 0) faults.silent_match = LinePattern{};
    return Action::kSilent;
  }
  if (faults.error_match.matches(line)) {
    if (faults.error_count != 0 && --faults.error_count == 0) faults.error_match = LinePattern{};
    return Action::kError;
  }
  return Action::kExecute;
}

std::string GrblFaultState::before_answer(const GrblFaults& faults) {
  ++answered_;
  ++answers_total_;
  if (faults.garbage_every_lines != 0 && answers_total_ % faults.garbage_every_lines == 0)
    return faults.garbage;
  return {};
}

bool GrblFaultState::drop_due(GrblFaults& faults) {
  if (faults.drop_after_lines != 0 && answered_ >= faults.drop_after_lines) {
    faults.drop_after_lines = 0;
    return true;
  }
  return false;
}

}  // namespace palp::devices::sim

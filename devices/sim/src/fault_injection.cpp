#include "palp/devices/sim/fault_injection.hpp"

#include <stdexcept>

#include "palp/config/strict_table.hpp"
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
         feed_override != 100 || rapid_override != 100 || input_lags_a_write;
}

bool LoadCellFaults::any() const {
  return drop_after_lines != 0 || garbage_every_lines != 0 || response_delay.count() != 0 ||
         silent_after_lines != 0 || stuck || saturated_channel != 0;
}

namespace {

using config::StrictTable;
using core::ConfigError;

constexpr int kMaxCount = 1'000'000'000;

std::size_t count(StrictTable& r, const std::string& name, std::size_t fallback, int lo = 0) {
  return static_cast<std::size_t>(r.integer(name, static_cast<int>(fallback), lo, kMaxCount));
}

std::chrono::milliseconds millis(StrictTable& r, const std::string& name, std::chrono::milliseconds fallback,
                                 int hi) {
  return std::chrono::milliseconds(r.integer(name, static_cast<int>(fallback.count()), 0, hi));
}

LinePattern pattern(StrictTable& r, const std::string& name, const LinePattern& fallback) {
  const auto text = r.string(name);
  if (!text) return fallback;
  try {
    return LinePattern(*text);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(r.key(name), e.what());
  }
}

// The keys every simulated device shares: connection drops, garbage, delays.
template <typename Faults>
void read_stream_faults(StrictTable& r, Faults& f) {
  f.drop_after_lines = count(r, "drop_after_lines", f.drop_after_lines);
  f.garbage_every_lines = count(r, "garbage_every_lines", f.garbage_every_lines);
  f.garbage = r.string("garbage", f.garbage);
  f.response_delay = millis(r, "response_delay_ms", f.response_delay, 600'000);
}

}  // namespace

GrblFaults grbl_faults_from_toml(const toml::table& table, const std::string& prefix) {
  StrictTable r(&table, prefix, config::TypeErrors::kExpectedOnly);
  GrblFaults f;
  read_stream_faults(r, f);
  f.silent_match = pattern(r, "silent_match", f.silent_match);
  f.silent_count = count(r, "silent_count", f.silent_count);
  f.error_match = pattern(r, "error_match", f.error_match);
  f.error_code = r.integer("error_code", f.error_code, 1, 255);
  f.error_count = count(r, "error_count", f.error_count);
  f.alarm_on_move = count(r, "alarm_on_move", f.alarm_on_move);
  f.alarm_code = r.integer("alarm_code", f.alarm_code, 1, 255);
  f.alarm_fraction = r.number("alarm_fraction", f.alarm_fraction, config::Range{0.0, 1.0});
  f.hold_match = pattern(r, "hold_match", f.hold_match);
  f.hold_count = count(r, "hold_count", f.hold_count, 1);
  f.hold_delay = millis(r, "hold_delay_ms", f.hold_delay, 3'600'000);
  f.hold_release = millis(r, "hold_release_ms", f.hold_release, 3'600'000);
  f.feed_override = r.integer("feed_override", f.feed_override, 10, 200);
  f.rapid_override = r.integer("rapid_override", f.rapid_override, 25, 100);
  if (f.rapid_override != 25 && f.rapid_override != 50 && f.rapid_override != 100)
    throw ConfigError(r.key("rapid_override"), "must be 25, 50 or 100");
  f.input_lags_a_write = r.boolean("input_lags_a_write").value_or(f.input_lags_a_write);
  r.finish();
  return f;
}

LoadCellFaults load_cell_faults_from_toml(const toml::table& table, const std::string& prefix) {
  StrictTable r(&table, prefix, config::TypeErrors::kExpectedOnly);
  LoadCellFaults f;
  read_stream_faults(r, f);
  f.silent_after_lines = count(r, "silent_after_lines", f.silent_after_lines);
  f.stuck = r.boolean("stuck").value_or(f.stuck);
  f.saturated_channel = r.integer("saturated_channel", f.saturated_channel, 0, 3);
  r.finish();
  return f;
}

FaultConfig fault_config_from_toml(const toml::table& table, const std::string& prefix) {
  StrictTable r(&table, prefix, config::TypeErrors::kExpectedOnly);
  FaultConfig config;
  if (const auto* t = r.table("stage")) config.stage = grbl_faults_from_toml(*t, r.key("stage"));
  if (const auto* t = r.table("actuators")) config.actuators = grbl_faults_from_toml(*t, r.key("actuators"));
  if (const auto* t = r.table("loadcells"))
    config.loadcells = load_cell_faults_from_toml(*t, r.key("loadcells"));
  r.finish();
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

#include "palp/devices/sim/fault_injection.hpp"

#include <stdexcept>

#include <fmt/format.h>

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

using config::Key;
using config::StrictTable;
using core::ConfigError;
using namespace fault_keys;

std::size_t count(StrictTable& r, const Key& k, std::size_t fallback) {
  return r.int64(k) ? static_cast<std::size_t>(*r.int64(k)) : fallback;
}

std::chrono::milliseconds millis(StrictTable& r, const Key& k, std::chrono::milliseconds fallback) {
  const auto v = r.int64(k);
  return v ? std::chrono::milliseconds(*v) : fallback;
}

LinePattern pattern(StrictTable& r, const Key& k, const LinePattern& fallback) {
  const auto text = r.string(k);
  if (!text) return fallback;
  try {
    return LinePattern(*text);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(r.key(k), e.what());
  }
}

// The keys every simulated device shares: connection drops, garbage, delays.
template <typename Faults>
void read_stream_faults(StrictTable& r, Faults& f) {
  f.drop_after_lines = count(r, kDrop, f.drop_after_lines);
  f.garbage_every_lines = count(r, kGarbageEvery, f.garbage_every_lines);
  f.garbage = r.string(kGarbage).value_or(f.garbage);
  f.response_delay = millis(r, kDelay, f.response_delay);
}

}  // namespace

GrblFaults grbl_faults_from_toml(const toml::table& table, const std::string& prefix) {
  StrictTable r(&table, kGrblFaultTable, prefix);
  GrblFaults f;
  read_stream_faults(r, f);
  f.silent_match = pattern(r, kSilentMatch, f.silent_match);
  f.silent_count = count(r, kSilentCount, f.silent_count);
  f.error_match = pattern(r, kErrorMatch, f.error_match);
  f.error_code = r.integer(kErrorCode).value_or(f.error_code);
  f.error_count = count(r, kErrorCount, f.error_count);
  f.alarm_on_move = count(r, kAlarmOnMove, f.alarm_on_move);
  f.alarm_code = r.integer(kAlarmCode).value_or(f.alarm_code);
  f.alarm_fraction = r.number(kAlarmFraction).value_or(f.alarm_fraction);
  f.hold_match = pattern(r, kHoldMatch, f.hold_match);
  f.hold_count = count(r, kHoldCount, f.hold_count);
  f.hold_delay = millis(r, kHoldDelay, f.hold_delay);
  f.hold_release = millis(r, kHoldRelease, f.hold_release);
  f.feed_override = r.integer(kFeedOverride).value_or(f.feed_override);
  f.rapid_override = r.integer(kRapidOverride).value_or(f.rapid_override);
  if (f.rapid_override != 25 && f.rapid_override != 50 && f.rapid_override != 100) {
    throw ConfigError(r.key(kRapidOverride), fmt::format("must be 25, 50 or 100, got {}", f.rapid_override));
  }
  f.input_lags_a_write = r.boolean(kInputLags).value_or(f.input_lags_a_write);
  r.finish();
  return f;
}

LoadCellFaults load_cell_faults_from_toml(const toml::table& table, const std::string& prefix) {
  StrictTable r(&table, kLoadCellFaultTable, prefix);
  LoadCellFaults f;
  read_stream_faults(r, f);
  f.silent_after_lines = count(r, kSilentAfter, f.silent_after_lines);
  f.stuck = r.boolean(kStuck).value_or(f.stuck);
  f.saturated_channel = r.integer(kSaturated).value_or(f.saturated_channel);
  r.finish();
  return f;
}

FaultConfig fault_config_from_toml(const toml::table& table, const std::string& prefix) {
  StrictTable r(&table, kFaultTable, prefix);
  FaultConfig config;
  if (const auto* t = r.table(kStageFaults)) config.stage = grbl_faults_from_toml(*t, r.key(kStageFaults));
  if (const auto* t = r.table(kActuatorFaults))
    config.actuators = grbl_faults_from_toml(*t, r.key(kActuatorFaults));
  if (const auto* t = r.table(kLoadCellFaults))
    config.loadcells = load_cell_faults_from_toml(*t, r.key(kLoadCellFaults));
  r.finish();
  return config;
}

std::vector<const config::KeyTable*> fault_key_tables() {
  return {&kFaultTable, &kGrblFaultTable, &kLoadCellFaultTable};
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

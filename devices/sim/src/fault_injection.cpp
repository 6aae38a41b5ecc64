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
using config::KeyTable;
using config::StrictTable;
using config::Type;
using core::ConfigError;

constexpr double kMaxCount = 1'000'000'000;

constexpr Key kDrop{.name = "drop_after_lines",
                    .type = Type::kInteger,
                    .range = {0.0, kMaxCount},
                    .fallback = 0,
                    .default_text = "0",
                    .doc = "close the connection after answering (sending) N lines; one-shot, 0 off"};
constexpr Key kGarbageEvery{.name = "garbage_every_lines",
                            .type = Type::kInteger,
                            .range = {0.0, kMaxCount},
                            .fallback = 0,
                            .default_text = "0",
                            .doc = "send a garbage line before every Nth answer (0 off)"};
constexpr Key kGarbage{.name = "garbage",
                       .type = Type::kString,
                       .default_text = "\"\\u0001\\u00fe%$#garbage\\r\\n\"",
                       .doc = "the garbage bytes"};
constexpr Key kDelay{.name = "response_delay_ms",
                     .type = Type::kInteger,
                     .unit = "ms",
                     .range = {0.0, 600000.0},
                     .fallback = 0,
                     .default_text = "0",
                     .doc = "hold every output chunk back this long (wall clock)"};
constexpr Key kSilentMatch{.name = "silent_match",
                           .type = Type::kString,
                           .default_text = "(none)",
                           .doc = "ECMAScript regex: lines matching it get no answer at all"};
constexpr Key kSilentCount{.name = "silent_count",
                           .type = Type::kInteger,
                           .range = {0.0, kMaxCount},
                           .fallback = 1,
                           .default_text = "1",
                           .doc = "how many lines to ignore (0: every match)"};
constexpr Key kErrorMatch{.name = "error_match",
                          .type = Type::kString,
                          .default_text = "(none)",
                          .doc = "regex: matching lines are answered error:N, not executed"};
constexpr Key kErrorCode{.name = "error_code",
                         .type = Type::kInteger,
                         .range = {1.0, 255.0},
                         .fallback = 20,
                         .default_text = "20",
                         .doc = "N of error:N"};
constexpr Key kErrorCount{.name = "error_count",
                          .type = Type::kInteger,
                          .range = {0.0, kMaxCount},
                          .fallback = 1,
                          .default_text = "1",
                          .doc = "how many times (0: every match)"};
constexpr Key kAlarmOnMove{.name = "alarm_on_move",
                           .type = Type::kInteger,
                           .range = {0.0, kMaxCount},
                           .fallback = 0,
                           .default_text = "0",
                           .doc = "the Nth move block started from now (1-based) raises ALARM (0 off)"};
constexpr Key kAlarmCode{.name = "alarm_code",
                         .type = Type::kInteger,
                         .range = {1.0, 255.0},
                         .fallback = 1,
                         .default_text = "1",
                         .doc = "ALARM:N (1, hard limit: position lost)"};
constexpr Key kAlarmFraction{.name = "alarm_fraction",
                             .range = {0.0, 1.0},
                             .fallback = 0.5,
                             .default_text = "0.5",
                             .doc = "fraction of that move covered when it fires"};
constexpr Key kHoldMatch{.name = "hold_match",
                         .type = Type::kString,
                         .default_text = "(none)",
                         .doc = "regex: the operator presses feed hold after a matching line ..."};
constexpr Key kHoldCount{.name = "hold_count",
                         .type = Type::kInteger,
                         .range = {1.0, kMaxCount},
                         .fallback = 1,
                         .default_text = "1",
                         .doc = "... at its Nth match (one-shot)"};
constexpr Key kHoldDelay{.name = "hold_delay_ms",
                         .type = Type::kInteger,
                         .unit = "ms",
                         .range = {0.0, 3600000.0},
                         .fallback = 0,
                         .default_text = "0",
                         .doc = "... this long (simulated) after the line arrived"};
constexpr Key kHoldRelease{
    .name = "hold_release_ms",
    .type = Type::kInteger,
    .unit = "ms",
    .range = {0.0, 3600000.0},
    .fallback = 0,
    .default_text = "0",
    .doc = "and cycle start this long (simulated) after the hold (0: never; the host sends ~)"};
constexpr Key kFeedOverride{
    .name = "feed_override",
    .type = Type::kInteger,
    .unit = "%",
    .range = {10.0, 200.0},
    .fallback = 100,
    .default_text = "100",
    .doc = "the operator keeps the feed override at N % (set again after every reset)"};
constexpr std::string_view kRapidNote = "25, 50 or 100";
constexpr Key kRapidOverride{.name = "rapid_override",
                             .type = Type::kInteger,
                             .unit = "%",
                             .range = {25.0, 100.0},
                             .fallback = 100,
                             .default_text = "100",
                             .doc = "the same for the rapid override",
                             .range_note = kRapidNote};
constexpr Key kInputLags{
    .name = "input_lags_a_write",
    .type = Type::kBoolean,
    .default_text = "false",
    .doc = "of each write only its first byte is read at once, the rest at the host's next write"};
constexpr Key kGrblKeys[] = {kDrop,        kGarbageEvery,  kGarbage,       kDelay,      kSilentMatch,
                             kSilentCount, kErrorMatch,    kErrorCode,     kErrorCount, kAlarmOnMove,
                             kAlarmCode,   kAlarmFraction, kHoldMatch,     kHoldCount,  kHoldDelay,
                             kHoldRelease, kFeedOverride,  kRapidOverride, kInputLags};

constexpr Key kSilentAfter{.name = "silent_after_lines",
                           .type = Type::kInteger,
                           .range = {0.0, kMaxCount},
                           .fallback = 0,
                           .default_text = "0",
                           .doc = "the stream goes silent after N readings on a connection (0 off)"};
constexpr Key kStuck{.name = "stuck",
                     .type = Type::kBoolean,
                     .default_text = "false",
                     .doc = "the board repeats its last reading forever"};
constexpr Key kSaturated{.name = "saturated_channel",
                         .type = Type::kInteger,
                         .range = {0.0, 3.0},
                         .fallback = 0,
                         .default_text = "0",
                         .doc = "that channel reads the ADC's positive end (0 off)"};
constexpr Key kLoadCellKeys[] = {kDrop, kGarbageEvery, kGarbage, kDelay, kSilentAfter, kStuck, kSaturated};

constexpr Key kStageFaults{
    .name = "stage", .type = Type::kTable, .doc = "the stage's GRBL ([simulator.faults.stage])"};
constexpr Key kActuatorFaults{
    .name = "actuators",
    .type = Type::kTable,
    .doc = "the actuation unit's GRBL (the same keys, [simulator.faults.actuators])"};
constexpr Key kLoadCellFaults{
    .name = "loadcells", .type = Type::kTable, .doc = "the load-cell board ([simulator.faults.loadcells])"};
constexpr Key kFaultKeys[] = {kStageFaults, kActuatorFaults, kLoadCellFaults};

constexpr KeyTable kFaultTable{
    "simulator.faults", "fault injection: each fault ends in its typed error within its timeout", kFaultKeys};
constexpr KeyTable kGrblFaultTable{
    "simulator.faults.stage", "faults of a simulated GRBL (the same keys for [simulator.faults.actuators])",
    kGrblKeys};
constexpr KeyTable kLoadCellFaultTable{"simulator.faults.loadcells",
                                       "faults of the simulated load-cell board", kLoadCellKeys};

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

#pragma once
// Faults the simulated devices can be told to commit, so that tests (and the operator,
// through a config file) can check that every failure ends in its typed error within its
// timeout. Faults are set from the `[simulator.faults]` TOML table or from test code
// (Simulator::set_faults / GrblEmulator::faults()).
//
// TOML keys (all optional; a missing table means no faults). Line counts are per
// connection; "one-shot" faults disarm after firing so that a reconnect works again.
//
// The keys (name, type, unit, range, default, doc) are listed once (fault_injection_keys.hpp,
// fault_key_tables()), and printed in docs/configuration-reference.md; the structs below take
// their defaults from them.
//
// Regex matching is done on the line as received, without its line end.

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "palp/config/key_list.hpp"
#include "palp/devices/sim/fault_injection_keys.hpp"

namespace palp::devices::sim {

inline constexpr const char* kDefaultGarbage = "\x01\xfe%$#garbage\r\n";

// A compiled regex together with its source text (for copying and printing).
class LinePattern {
 public:
  LinePattern() = default;
  // Throws std::invalid_argument naming the pattern if it does not compile.
  explicit LinePattern(std::string pattern);
  bool matches(std::string_view line) const;
  const std::string& text() const { return text_; }
  bool empty() const { return !regex_; }

 private:
  std::string text_;
  std::shared_ptr<const std::regex> regex_;
};

struct GrblFaults {
  std::size_t drop_after_lines = static_cast<std::size_t>(fault_keys::kDrop.fallback);
  std::size_t garbage_every_lines = static_cast<std::size_t>(fault_keys::kGarbageEvery.fallback);
  std::string garbage = kDefaultGarbage;
  std::chrono::milliseconds response_delay{fault_keys::kDelay.fallback_int()};
  LinePattern silent_match;
  std::size_t silent_count = static_cast<std::size_t>(fault_keys::kSilentCount.fallback);
  LinePattern error_match;
  int error_code = fault_keys::kErrorCode.fallback_int();
  std::size_t error_count = static_cast<std::size_t>(fault_keys::kErrorCount.fallback);
  std::size_t alarm_on_move = static_cast<std::size_t>(fault_keys::kAlarmOnMove.fallback);
  int alarm_code = fault_keys::kAlarmCode.fallback_int();
  double alarm_fraction = fault_keys::kAlarmFraction.fallback;
  LinePattern hold_match;
  std::size_t hold_count = static_cast<std::size_t>(fault_keys::kHoldCount.fallback);
  std::chrono::milliseconds hold_delay{fault_keys::kHoldDelay.fallback_int()};
  std::chrono::milliseconds hold_release{fault_keys::kHoldRelease.fallback_int()};
  int feed_override = fault_keys::kFeedOverride.fallback_int();
  int rapid_override = fault_keys::kRapidOverride.fallback_int();
  bool input_lags_a_write = fault_keys::kInputLags.fallback_bool();

  bool any() const;
};

struct LoadCellFaults {
  std::size_t drop_after_lines = static_cast<std::size_t>(fault_keys::kDrop.fallback);
  std::size_t garbage_every_lines = static_cast<std::size_t>(fault_keys::kGarbageEvery.fallback);
  std::string garbage = kDefaultGarbage;
  std::chrono::milliseconds response_delay{fault_keys::kDelay.fallback_int()};
  std::size_t silent_after_lines = static_cast<std::size_t>(fault_keys::kSilentAfter.fallback);
  bool stuck = fault_keys::kStuck.fallback_bool();
  int saturated_channel = fault_keys::kSaturated.fallback_int();  // 1..3, 0 = off

  bool any() const;
};

struct FaultConfig {
  GrblFaults stage;
  GrblFaults actuators;
  LoadCellFaults loadcells;
};

// `table` is the [simulator.faults] table; `prefix` its dotted name for errors. Throws
// palp::core::ConfigError(full key, reason) for unknown keys, wrong types, bad values.
FaultConfig fault_config_from_toml(const toml::table& table, const std::string& prefix = "simulator.faults");
GrblFaults grbl_faults_from_toml(const toml::table& table, const std::string& prefix);
LoadCellFaults load_cell_faults_from_toml(const toml::table& table, const std::string& prefix);
// The key lists of [simulator.faults] and its subtables.
std::vector<const config::KeyTable*> fault_key_tables();

// The per-connection bookkeeping that turns a GrblFaults into decisions, line by line.
class GrblFaultState {
 public:
  enum class Action { kExecute, kSilent, kError };

  // A new connection: per-connection counters restart.
  void on_connect() { answered_ = 0; }
  // Decides what to do with a received line (consumes one-shot counts).
  Action on_line(GrblFaults& faults, std::string_view line);
  // Called for each answer sent; returns garbage to put before it ("" for none), and
  // whether the connection must now be dropped (drop_after_lines reached; disarms it).
  std::string before_answer(const GrblFaults& faults);
  bool drop_due(GrblFaults& faults);

 private:
  std::size_t answered_ = 0;
  std::size_t answers_total_ = 0;
};

}  // namespace palp::devices::sim

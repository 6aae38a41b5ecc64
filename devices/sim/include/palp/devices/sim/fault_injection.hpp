#pragma once
// Faults the simulated devices can be told to commit, so that tests (and the operator,
// through a config file) can check that every failure ends in its typed error within its
// timeout. Faults are set from the `[simulator.faults]` TOML table or from test code
// (Simulator::set_faults / GrblEmulator::faults()).
//
// TOML keys (all optional; a missing table means no faults). Line counts are per
// connection; "one-shot" faults disarm after firing so that a reconnect works again.
//
//   [simulator.faults.stage]          (same keys for [simulator.faults.actuators])
//   | key                 | type    | meaning |
//   |---------------------|---------|---------|
//   | drop_after_lines    | int >=0 | close the connection after answering N lines (one-shot; 0 off) |
//   | garbage_every_lines | int >=0 | send a garbage line before every Nth answer (0 off) |
//   | garbage             | string  | the garbage bytes (default "\u0001\u00fe%$#garbage\r\n") |
//   | response_delay_ms   | int >=0 | hold every output chunk back this long (wall clock) |
//   | silent_match        | string  | ECMAScript regex: lines matching it get no answer at all |
//   | silent_count        | int >=0 | how many lines to ignore (default 1; 0 = every match) |
//   | error_match         | string  | regex: matching lines are answered error:N, not executed |
//   | error_code          | int >0  | N (default 20) |
//   | error_count         | int >=0 | how many times (default 1; 0 = every match) |
//   | alarm_on_move       | int >=0 | the Nth move block started from now (1-based) raises ALARM (0 off) |
//   | alarm_code          | int >0  | ALARM:N (default 1, hard limit: position lost) |
//   | alarm_fraction      | float   | fraction of that move covered when it fires, [0, 1] (default 0.5) |
//   | hold_match          | string  | regex: the operator presses feed hold after a matching line ... |
//   | hold_count          | int >=0 | ... at its Nth match (default 1; one-shot) |
//   | hold_delay_ms       | int >=0 | ... this long (simulated) after the line arrived (default 0) |
//   | hold_release_ms     | int >=0 | and cycle start this long (simulated) after the hold (0: never, the host must send '~') |
//   | feed_override       | int     | the operator keeps the feed override at N % (set again after every reset), [10, 200] (default 100) |
//   | rapid_override      | int     | the same for the rapid override: 25, 50 or 100 (default 100) |
//   | input_lags_a_write  | bool    | of each write from the host only its first byte is read at once, the rest when the host next writes (the host build of GRBL) |
//
//   [simulator.faults.loadcells]
//   | key                 | type    | meaning |
//   |---------------------|---------|---------|
//   | drop_after_lines    | int >=0 | close the connection after sending N readings (one-shot) |
//   | garbage_every_lines | int >=0 | a garbage line before every Nth reading |
//   | garbage             | string  | as above |
//   | response_delay_ms   | int >=0 | hold readings back this long (wall clock) |
//   | silent_after_lines  | int >=0 | the stream goes silent after N readings on a connection (0 off) |
//   | stuck               | bool    | the board repeats its last reading forever |
//   | saturated_channel   | int 1-3 | that channel reads the ADC's positive end (0 off) |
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
  std::size_t drop_after_lines = 0;
  std::size_t garbage_every_lines = 0;
  std::string garbage = kDefaultGarbage;
  std::chrono::milliseconds response_delay{0};
  LinePattern silent_match;
  std::size_t silent_count = 1;
  LinePattern error_match;
  int error_code = 20;
  std::size_t error_count = 1;
  std::size_t alarm_on_move = 0;
  int alarm_code = 1;
  double alarm_fraction = 0.5;
  LinePattern hold_match;
  std::size_t hold_count = 1;
  std::chrono::milliseconds hold_delay{0};
  std::chrono::milliseconds hold_release{0};
  int feed_override = 100;
  int rapid_override = 100;
  bool input_lags_a_write = false;

  bool any() const;
};

struct LoadCellFaults {
  std::size_t drop_after_lines = 0;
  std::size_t garbage_every_lines = 0;
  std::string garbage = kDefaultGarbage;
  std::chrono::milliseconds response_delay{0};
  std::size_t silent_after_lines = 0;
  bool stuck = false;
  int saturated_channel = 0;  // 1..3, 0 = off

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

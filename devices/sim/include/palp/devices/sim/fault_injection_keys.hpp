#pragma once
// The key lists of [simulator.faults] and its subtables: name, type, unit, range, default,
// doc. Each default is written here once: the fault structs of fault_injection.hpp
// initialise their members from these keys. No toml++ here.

#include <string_view>

#include "palp/config/key_list.hpp"

namespace palp::devices::sim::fault_keys {

using config::Key;
using config::KeyTable;
using config::Type;

inline constexpr double kMaxCount = 1'000'000'000;

inline constexpr Key kDrop{.name = "drop_after_lines",
                           .type = Type::kInteger,
                           .range = {0.0, kMaxCount},
                           .fallback = 0,
                           .doc = "close the connection after answering (sending) N lines; one-shot, 0 off"};
inline constexpr Key kGarbageEvery{.name = "garbage_every_lines",
                                   .type = Type::kInteger,
                                   .range = {0.0, kMaxCount},
                                   .fallback = 0,
                                   .doc = "send a garbage line before every Nth answer (0 off)"};
inline constexpr Key kGarbage{.name = "garbage",
                              .type = Type::kString,
                              .default_text = "\"\\u0001\\u00fe%$#garbage\\r\\n\"",
                              .doc = "the garbage bytes"};
inline constexpr Key kDelay{.name = "response_delay_ms",
                            .type = Type::kInteger,
                            .unit = "ms",
                            .range = {0.0, 600000.0},
                            .fallback = 0,
                            .doc = "hold every output chunk back this long (wall clock)"};
inline constexpr Key kSilentMatch{.name = "silent_match",
                                  .type = Type::kString,
                                  .default_text = "(none)",
                                  .doc = "ECMAScript regex: lines matching it get no answer at all"};
inline constexpr Key kSilentCount{.name = "silent_count",
                                  .type = Type::kInteger,
                                  .range = {0.0, kMaxCount},
                                  .fallback = 1,
                                  .doc = "how many lines to ignore (0: every match)"};
inline constexpr Key kErrorMatch{.name = "error_match",
                                 .type = Type::kString,
                                 .default_text = "(none)",
                                 .doc = "regex: matching lines are answered error:N, not executed"};
inline constexpr Key kErrorCode{.name = "error_code",
                                .type = Type::kInteger,
                                .range = {1.0, 255.0},
                                .fallback = 20,
                                .doc = "N of error:N"};
inline constexpr Key kErrorCount{.name = "error_count",
                                 .type = Type::kInteger,
                                 .range = {0.0, kMaxCount},
                                 .fallback = 1,
                                 .doc = "how many times (0: every match)"};
inline constexpr Key kAlarmOnMove{
    .name = "alarm_on_move",
    .type = Type::kInteger,
    .range = {0.0, kMaxCount},
    .fallback = 0,
    .doc = "the Nth move block started from now (1-based) raises ALARM (0 off)"};
inline constexpr Key kAlarmCode{.name = "alarm_code",
                                .type = Type::kInteger,
                                .range = {1.0, 255.0},
                                .fallback = 1,
                                .doc = "ALARM:N (1, hard limit: position lost)"};
inline constexpr Key kAlarmFraction{.name = "alarm_fraction",
                                    .range = {0.0, 1.0},
                                    .fallback = 0.5,
                                    .doc = "fraction of that move covered when it fires"};
inline constexpr Key kHoldMatch{.name = "hold_match",
                                .type = Type::kString,
                                .default_text = "(none)",
                                .doc = "regex: the operator presses feed hold after a matching line ..."};
inline constexpr Key kHoldCount{.name = "hold_count",
                                .type = Type::kInteger,
                                .range = {1.0, kMaxCount},
                                .fallback = 1,
                                .doc = "... at its Nth match (one-shot)"};
inline constexpr Key kHoldDelay{.name = "hold_delay_ms",
                                .type = Type::kInteger,
                                .unit = "ms",
                                .range = {0.0, 3600000.0},
                                .fallback = 0,
                                .doc = "... this long (simulated) after the line arrived"};
inline constexpr Key kHoldRelease{
    .name = "hold_release_ms",
    .type = Type::kInteger,
    .unit = "ms",
    .range = {0.0, 3600000.0},
    .fallback = 0,
    .doc = "and cycle start this long (simulated) after the hold (0: never; the host sends ~)"};
inline constexpr Key kFeedOverride{
    .name = "feed_override",
    .type = Type::kInteger,
    .unit = "%",
    .range = {10.0, 200.0},
    .fallback = 100,
    .doc = "the operator keeps the feed override at N % (set again after every reset)"};
inline constexpr std::string_view kRapidNote = "25, 50 or 100";
inline constexpr Key kRapidOverride{.name = "rapid_override",
                                    .type = Type::kInteger,
                                    .unit = "%",
                                    .range = {25.0, 100.0},
                                    .fallback = 100,
                                    .doc = "the same for the rapid override",
                                    .range_note = kRapidNote};
inline constexpr Key kInputLags{
    .name = "input_lags_a_write",
    .type = Type::kBoolean,
    .fallback = 0.0,
    .doc = "of each write only its first byte is read at once, the rest at the host's next write"};
inline constexpr Key kGrblKeys[] = {kDrop,        kGarbageEvery,  kGarbage,       kDelay,      kSilentMatch,
                                    kSilentCount, kErrorMatch,    kErrorCode,     kErrorCount, kAlarmOnMove,
                                    kAlarmCode,   kAlarmFraction, kHoldMatch,     kHoldCount,  kHoldDelay,
                                    kHoldRelease, kFeedOverride,  kRapidOverride, kInputLags};

inline constexpr Key kSilentAfter{.name = "silent_after_lines",
                                  .type = Type::kInteger,
                                  .range = {0.0, kMaxCount},
                                  .fallback = 0,
                                  .doc = "the stream goes silent after N readings on a connection (0 off)"};
inline constexpr Key kStuck{.name = "stuck",
                            .type = Type::kBoolean,
                            .fallback = 0.0,
                            .doc = "the board repeats its last reading forever"};
inline constexpr Key kSaturated{.name = "saturated_channel",
                                .type = Type::kInteger,
                                .range = {0.0, 3.0},
                                .fallback = 0,
                                .doc = "that channel reads the ADC's positive end (0 off)"};
inline constexpr Key kLoadCellKeys[] = {kDrop,        kGarbageEvery, kGarbage,  kDelay,
                                        kSilentAfter, kStuck,        kSaturated};

inline constexpr Key kStageFaults{
    .name = "stage", .type = Type::kTable, .doc = "the stage's GRBL ([simulator.faults.stage])"};
inline constexpr Key kActuatorFaults{
    .name = "actuators",
    .type = Type::kTable,
    .doc = "the actuation unit's GRBL (the same keys, [simulator.faults.actuators])"};
inline constexpr Key kLoadCellFaults{
    .name = "loadcells", .type = Type::kTable, .doc = "the load-cell board ([simulator.faults.loadcells])"};
inline constexpr Key kFaultKeys[] = {kStageFaults, kActuatorFaults, kLoadCellFaults};

inline constexpr KeyTable kFaultTable{
    "simulator.faults", "fault injection: each fault ends in its typed error within its timeout", kFaultKeys};
inline constexpr KeyTable kGrblFaultTable{
    "simulator.faults.stage", "faults of a simulated GRBL (the same keys for [simulator.faults.actuators])",
    kGrblKeys};
inline constexpr KeyTable kLoadCellFaultTable{"simulator.faults.loadcells",
                                              "faults of the simulated load-cell board", kLoadCellKeys};

}  // namespace palp::devices::sim::fault_keys

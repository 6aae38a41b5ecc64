#pragma once
// The key lists of a validation plan file (its root, then a [[configurations]] table): name,
// type, unit, range, default, doc. Each default is written here once: ValidationPlan
// (validation_plan.hpp) initialises its members from these keys and the reader takes an absent
// key's default from them. No toml++ here.

#include "palp/config/key_list.hpp"

namespace palp::procedures::keys {

using config::Key;
using config::KeyTable;
using config::Range;
using config::Type;

inline constexpr double kMaxLoadG = 2000.0;

inline constexpr Key kRepeats{.name = "repeats",
                              .type = Type::kInteger,
                              .range = {1.0, 100.0},
                              .fallback = 3.0,
                              .doc = "each load sensed this many times"};
inline constexpr Key kReadings{.name = "readings",
                               .type = Type::kInteger,
                               .range = {1.0, 1000.0},
                               .fallback = 16.0,
                               .doc = "load-cell readings averaged per measurement"};
inline constexpr Key kTareReadings{.name = "tare_readings",
                                   .type = Type::kInteger,
                                   .range = {1.0, 1000.0},
                                   .fallback = 32.0,
                                   .doc = "readings of the unloaded baseline (tare)"};
inline constexpr Key kSettle{.name = "settle_s",
                             .unit = "s",
                             .range = Range::non_negative(60.0),
                             .fallback = 0.5,
                             .doc = "wait after hanging a load"};
inline constexpr Key kLoads{.name = "loads_g",
                            .type = Type::kList,
                            .unit = "g",
                            .range = {0.0, kMaxLoadG, true, false},
                            .default_text = "5.4, 15.4, ..., 55.4",
                            .doc = "the loads of every configuration that gives none",
                            .range_note = "1 to 100 values"};
inline constexpr Key kConfigurations{
    .name = "configurations",
    .type = Type::kTables,
    .default_text = "(required)",
    .doc = "the configurations psi and their force directions ([[configurations]])",
    .range_note = "1 to 50 tables"};
inline constexpr Key kPlanKeys[] = {kRepeats, kReadings, kTareReadings, kSettle, kLoads, kConfigurations};
inline constexpr KeyTable kPlanTable{
    "", "a validation plan (`palpate validate --plan`): Experiment I; the default is Table IV", kPlanKeys};

inline constexpr Key kThetaDeg{.name = "theta_deg",
                               .unit = "deg",
                               .range = {0.0, 180.0},
                               .default_text = "(required)",
                               .doc = "theta_L",
                               .range_note = "not within 2 deg of 90 (straight: rank 1)"};
inline constexpr Key kDeltaDeg{.name = "delta_deg",
                               .unit = "deg",
                               .range = {-360.0, 360.0},
                               .default_text = "(required)",
                               .doc = "delta"};
inline constexpr Key kDirectionDeg{.name = "direction_deg",
                                   .unit = "deg",
                                   .range = {-360.0, 360.0},
                                   .default_text = "(required)",
                                   .doc = "the force's direction from the base x axis"};
inline constexpr Key kConfigurationLoads{.name = "loads_g",
                                         .type = Type::kList,
                                         .unit = "g",
                                         .range = {0.0, kMaxLoadG, true, false},
                                         .default_text = "the file's loads_g",
                                         .doc = "this configuration's loads",
                                         .range_note = "1 to 100 values"};
inline constexpr Key kConfigurationKeys[] = {kThetaDeg, kDeltaDeg, kDirectionDeg, kConfigurationLoads};
inline constexpr KeyTable kConfigurationTable{"configurations", "one configuration ([[configurations]])",
                                              kConfigurationKeys};

}  // namespace palp::procedures::keys

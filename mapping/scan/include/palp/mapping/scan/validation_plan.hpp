#pragma once
// What `palpate validate` does (the paper's Experiment I): at each configuration psi =
// (theta_L, delta), known loads hung on the tip in one direction parallel to the base
// XY-plane, each sensed `repeats` times. The default is the paper's Table IV. A plan file
// is strict TOML:
//
// The keys (name, type, unit, range, default, doc): validation_plan_keys.hpp
// (validation_plan_key_tables()), printed in docs/configuration-reference.md.

#include <filesystem>
#include <string>
#include <vector>

#include "palp/config/key_list.hpp"
#include "palp/mapping/scan/validation_plan_keys.hpp"

namespace palp::procedures {

struct ValidationConfiguration {
  double theta_deg = 0.0;
  double delta_deg = 0.0;
  double direction_deg = 0.0;
  std::vector<double> loads_g;
};

struct ValidationPlan {
  std::vector<ValidationConfiguration> configurations;
  int repeats = keys::kRepeats.fallback_int();
  int readings = keys::kReadings.fallback_int();
  int tare_readings = keys::kTareReadings.fallback_int();
  double settle_s = keys::kSettle.fallback;
  std::string text;    // the TOML it was read from, or the built-in plan's name
  std::string source;  // file name, or "Table IV"

  int loads() const;  // rows of the result: loads summed over the configurations
};

// The paper's Table IV: (60, 0), (30, -90), (45, 135) deg at -3.8, -31.2, 40.6 deg from the
// base x axis, 5.4 to 55.4 g in 10 g steps, three repeats.
ValidationPlan table_iv_plan();

// Throws core::ConfigError naming the dotted key ("configurations[1].theta_deg").
ValidationPlan parse_validation_plan(std::string text, std::string source);
ValidationPlan load_validation_plan(const std::filesystem::path& path);

// The plan file's key lists (its root, then a [[configurations]] table).
std::vector<const config::KeyTable*> validation_plan_key_tables();

}  // namespace palp::procedures

#pragma once
// What `palpate validate` does (the paper's Experiment I): at each configuration psi =
// (theta_L, delta), known loads hung on the tip in one direction parallel to the base
// XY-plane, each sensed `repeats` times. The default is the paper's Table IV. A plan file
// is strict TOML:
//
// | key                          | default       | unit | meaning |
// |------------------------------|---------------|------|---------|
// | repeats                      | 3             | -    | each load sensed this many times, [1, 100] |
// | readings                     | 16            | -    | load-cell readings averaged per measurement, [1,
// 1000] | | tare_readings                | 32            | -    | readings of the unloaded baseline (tare),
// [1, 1000] | | settle_s                     | 0.5           | s    | wait after hanging a load, [0, 60] | |
// loads_g                      | 5.4 .. 55.4   | g    | the loads of every configuration that gives none,
// 1-100 values in (0, 2000] | | [[configurations]] theta_deg | (required)    | deg  | theta_L, [0, 180], not
// within 2 deg of 90 (straight: rank 1) | |   delta_deg                  | (required)    | deg  | delta,
// [-360, 360] | |   direction_deg              | (required)    | deg  | the force's direction from the base x
// axis, [-360, 360] | |   loads_g                    | the file's    | g    | this configuration's loads |

#include <filesystem>
#include <string>
#include <vector>

namespace palp::procedures {

struct ValidationConfiguration {
  double theta_deg = 0.0;
  double delta_deg = 0.0;
  double direction_deg = 0.0;
  std::vector<double> loads_g;
};

struct ValidationPlan {
  std::vector<ValidationConfiguration> configurations;
  int repeats = 3;
  int readings = 16;
  int tare_readings = 32;
  double settle_s = 0.5;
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

}  // namespace palp::procedures

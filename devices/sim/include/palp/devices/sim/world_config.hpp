#pragma once
// Configuration of the simulated world: every physical constant of the simulator lives
// here (phantom-physics.md: "keep every constant in a config file"). Units are the edge
// units of the TOML file (mm, mm/min, mm/s^2, kPa, GPa, degrees, grams-force, Hz) and the
// names carry them; the models convert to SI when they are built.
//
// TOML keys (parsed by world_config_from_toml, sim/world_config_toml.hpp). The table is
// normally `[simulator]`. Every key is optional; the keys (name, type, unit, range, default,
// doc) are listed once, with the reader (world_config_toml.cpp, world_key_tables()), and
// printed in docs/configuration-reference.md. The defaults are the structs' below.
//
// With the defaults the robot held at theta_L = 60 deg, delta = 0 has its tip at about
// (95, 40, 40) mm in S; the phantom's untilted surface touches the tip sphere at stage
// Z ~ 23.5 mm; the sample point under the tip is p_K_xy = p_ST_xy - origin_xy - MPos_xy.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "palp/core/robot_parameters.hpp"
#include "palp/devices/sim/clock.hpp"

namespace palp::devices::sim {

using Array3 = std::array<double, 3>;

struct ClockConfig {
  ClockMode mode = ClockMode::kInstant;
  double factor = 1.0;
};

// One GRBL-driven three-axis device: the XYZ stage or the robot's actuation unit.
struct AxesConfig {
  Array3 min_mm{0.0, 0.0, 0.0};
  Array3 max_mm{100.0, 50.0, 40.0};
  Array3 max_rate_mm_per_min{3000.0, 3000.0, 1200.0};
  Array3 acceleration_mm_per_s2{200.0, 200.0, 100.0};
  Array3 initial_mm{50.0, 25.0, 0.0};
  Array3 home_mm{0.0, 0.0, 0.0};
  double homing_feed_mm_per_min = 1000.0;
  bool homing_enabled = false;
  bool soft_limits = true;
  // Motion takes this many times longer than the rates and accelerations above say (the
  // host build of GRBL runs its steppers slower than real time); dwells are not scaled.
  double motion_time_scale = 1.0;

  // Throws palp::core::ConfigError("<prefix>.<key>", reason).
  void validate(const std::string& prefix) const;
};

AxesConfig default_stage_config();
AxesConfig default_actuators_config();

struct InclusionConfig {
  double x_mm = 0.0;  // centre, sample frame K
  double y_mm = 0.0;
  double diameter_mm = 0.0;
  double depth_mm = 0.0;  // top of the ball below the (local) surface
};

struct ModulusFieldConfig {
  double relative_std = 0.03;
  double correlation_mm = 3.0;
  int modes = 64;
  std::uint64_t seed = 1;
};

struct PhantomConfig {
  Array3 origin_mm{0.0, 0.0, 0.0};
  std::array<double, 2> size_mm{90.0, 35.0};
  double thickness_mm = 15.0;
  double tilt_x_deg = 0.0;
  double tilt_y_deg = 0.0;
  double youngs_modulus_kpa = 90.0;
  double poisson_ratio = 0.5;
  double friction_coefficient = 0.3;
  double friction_velocity_mm_per_s = 0.01;
  double thin_layer_chi_max = 1.2;
  ModulusFieldConfig modulus_field;
  std::vector<InclusionConfig> inclusions;

  void validate(const std::string& prefix) const;
};

struct RobotMountConfig {
  Array3 rpy_deg{0.0, -90.0, 0.0};
  Array3 translation_mm{52.8, -40.0, -47.3};
};

struct RobotConfig {
  double length_mm = 50.0;
  double pitch_radius_mm = 3.0;
  double youngs_modulus_gpa = 62.0;
  double backbone_outer_diameter_mm = 0.889;
  double backbone_inner_diameter_mm = 0.762;
  double kappa = 1.0;
  double theta_c_deg = 0.0;
  double tip_radius_mm = 1.5;
  RobotMountConfig mount;

  // The TRUE robot's parameters in SI (core's RobotParameters).
  core::RobotParameters parameters() const;
  void validate(const std::string& prefix) const;
};

struct LoadCellConfig {
  double rate_hz = 80.0;
  double latency_ms = 20.0;
  int adc_bits = 12;
  Array3 gain_g_per_count{1.0, 1.0, 1.0};
  Array3 offset_counts{0.0, 0.0, 0.0};
  double pretension_g = 200.0;

  void validate(const std::string& prefix) const;
};

struct NoiseConfig {
  double load_cell_g = 10.0;
  double drift_g = 2.0;
  double drift_period_s = 600.0;
  std::uint64_t seed = 2;  // the TOML default is simulator.seed + 1

  void validate(const std::string& prefix) const;
};

struct WorldConfig {
  std::uint64_t seed = 1;
  ClockConfig clock;
  AxesConfig stage = default_stage_config();
  AxesConfig actuators = default_actuators_config();
  PhantomConfig phantom;
  RobotConfig robot;
  LoadCellConfig load_cells;
  NoiseConfig noise;

  // Every section's validate() with prefix "simulator" (or the given one).
  void validate(const std::string& prefix = "simulator") const;
};

// The paper's Experiment II strip (the content of fixtures/sim_world.toml): a 90 x 35 x
// 15 mm Ecoflex-00-50-like block (15 mm: the 12.69 mm ball must fit), balls of 6.34, 9.51, 12.69 mm with tops 0.5 mm deep,
// centred on y = 17.5 mm at x = 20, 45, 70 mm in K. The 80 x 25 mm region of interest is
// K's [5, 85] x [5, 30], i.e. stage MPos [10, 90] x [10, 35] with the default mount; the
// balls are under the tip at MPos (75, 22.5), (50, 22.5), (25, 22.5).
WorldConfig paper_world_config();

}  // namespace palp::devices::sim

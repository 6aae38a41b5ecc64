#pragma once
// Configuration of the simulated world: every physical constant of the simulator lives
// here (phantom-physics.md: "keep every constant in a config file"). Units are the edge
// units of the TOML file (mm, mm/min, mm/s^2, kPa, GPa, degrees, grams-force, Hz) and the
// names carry them; the models convert to SI when they are built.
//
// TOML keys (parsed by world_config_from_toml, sim/world_config_toml.hpp). The table is
// normally `[simulator]`; keys below are relative to it. Every key is optional.
//
// | key                                   | default            | unit     | meaning |
// |---------------------------------------|--------------------|----------|---------|
// | seed                                  | 1                  | -        | master seed (modulus field, noise) unless overridden below |
// | clock.mode                            | "instant"          | -        | "realtime", "scaled" or "instant" |
// | clock.factor                          | 1.0                | -        | simulated s per wall s (scaled mode), [0.001, 1e6] |
// | stage.min_mm                          | [0, 0, 0]          | mm       | travel lower limits X, Y, Z (MPos, stage frame S), [-1e5, 1e5] |
// | stage.max_mm                          | [100, 50, 40]      | mm       | travel upper limits (> min), [-1e5, 1e5] |
// | stage.max_rate_mm_per_min             | [3000, 3000, 1200] | mm/min   | max rate per axis ($110-$112), [1, 100000] |
// | stage.acceleration_mm_per_s2          | [200, 200, 100]    | mm/s^2   | acceleration per axis ($120-$122), [1, 100000] |
// | stage.initial_mm                      | [50, 25, 0]        | mm       | position at power-up (inside travel) |
// | stage.home_mm                         | [0, 0, 0]          | mm       | position reached by homing (inside travel) |
// | stage.homing_feed_mm_per_min          | 1000               | mm/min   | homing speed, [1, 100000] |
// | stage.homing_enabled                  | false              | -        | $22: boot locked in alarm until $H/$X (the emulator uses it) |
// | stage.soft_limits                     | true               | -        | $20: a target outside travel raises ALARM:2 |
// | stage.motion_time_scale               | 1                  | -        | motion takes this many times longer than rates/accelerations say, [1, 100] |
// | actuators.*                           | see below          |          | same keys, the robot's actuation GRBL (X,Y,Z = q1,q2,q3) |
// |   actuators.min_mm / max_mm           | [-6]*3 / [6]*3     | mm       | |
// |   actuators.max_rate_mm_per_min       | [600]*3            | mm/min   | |
// |   actuators.acceleration_mm_per_s2    | [100]*3            | mm/s^2   | |
// |   actuators.initial_mm / home_mm      | [0]*3 / [0]*3      | mm       | q = 0 is the straight robot |
// |   actuators.homing_feed_mm_per_min    | 300                | mm/min   | |
// |   actuators.homing_enabled/soft_limits| false / true       | -        | |
// | phantom.origin_mm                     | [0, 0, 0]          | mm       | sample corner (frame K origin) on the carriage, in S at MPos 0 |
// | phantom.size_mm                       | [90, 35]           | mm       | block size along K's x and y, > 0 |
// | phantom.thickness_mm                  | 15                 | mm       | block thickness at its centre, > 0 |
// | phantom.tilt_x_deg                    | 0                  | deg      | surface rises along +x by tan(tilt_x), |tilt| < 30 |
// | phantom.tilt_y_deg                    | 0                  | deg      | surface rises along +y by tan(tilt_y), |tilt| < 30 |
// | phantom.youngs_modulus_kpa            | 90                 | kPa      | silicone E (Ecoflex 00-50 ~ 90), > 0 |
// | phantom.poisson_ratio                 | 0.5                | -        | nu in [0, 0.5] |
// | phantom.friction_coefficient          | 0.3                | -        | Coulomb mu, >= 0 |
// | phantom.friction_velocity_mm_per_s    | 0.01               | mm/s     | regularisation of sign(v): mu F_n v/sqrt(v^2+v0^2), >= 1e-6 |
// | phantom.thin_layer_chi_max            | 1.2                | -        | smooth saturation of chi = sqrt(R d)/h (Dimitriadis fit valid to ~1), > 0 |
// | phantom.modulus_field.relative_std    | 0.03               | -        | std of E / E0 - 1, in [0, 0.3] |
// | phantom.modulus_field.correlation_mm  | 3                  | mm       | Gaussian correlation length, >= 0.01 |
// | phantom.modulus_field.modes           | 64                 | -        | random Fourier modes, 1..4096 |
// | phantom.modulus_field.seed            | seed               | -        | |
// | [[phantom.inclusions]] x_mm, y_mm     | (required)         | mm       | ball centre in K (inside the block) |
// |   diameter_mm                         | (required)         | mm       | > 0 |
// |   depth_mm                            | (required)         | mm       | top of the ball below the surface, >= 0; ball inside the block |
// | robot.length_mm                       | 50                 | mm       | L (Table II) |
// | robot.pitch_radius_mm                 | 3                  | mm       | r |
// | robot.youngs_modulus_gpa              | 62                 | GPa      | E of all backbones |
// | robot.backbone_outer_diameter_mm      | 0.889              | mm       | all backbones |
// | robot.backbone_inner_diameter_mm      | 0.762              | mm       | all backbones |
// | robot.kappa                           | 1.0                | -        | calibration (32)-(34) of the TRUE robot |
// | robot.theta_c_deg                     | 0                  | deg      | calibration theta_c of the true robot |
// | robot.tip_radius_mm                   | 1.5                | mm       | rigid sphere centred at the tip point T, > 0 |
// | robot.mount.rpy_deg                   | [0, -90, 0]        | deg      | R_BS = Rz(yaw) Ry(pitch) Rx(roll): stage frame S in base frame B |
// | robot.mount.translation_mm            | [52.8, -40, -47.3] | mm       | p_BS_B: origin of S in B |
// | load_cells.rate_hz                    | 80                 | Hz       | readings per second, [1, 1000] |
// | load_cells.latency_ms                 | 20                 | ms       | a reading leaves the board this long after the force it shows (HX711 filter settling plus serial), [0, 1000] |
// | load_cells.adc_bits                   | 12                 | bit      | signed counts in [-2^(b-1), 2^(b-1) - 1], 8..24 |
// | load_cells.gain_g_per_count           | [1, 1, 1]          | g/count  | counts = tau_g / gain + offset, != 0 |
// | load_cells.offset_counts              | [0, 0, 0]          | count    | |
// | load_cells.pretension_g               | 200                | g        | common-mode pretension on the three backbones |
// | noise.load_cell_g                     | 10                 | g        | uniform noise half-width per reading (paper: +-10 g), >= 0 |
// | noise.drift_g                         | 2                  | g        | slow drift amplitude per channel, >= 0 |
// | noise.drift_period_s                  | 600                | s        | drift period, >= 1 |
// | noise.seed                            | seed + 1           | -        | |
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

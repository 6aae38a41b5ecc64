#pragma once
// Configuration of the simulated world: every physical constant of the simulator lives
// here (phantom-physics.md: "keep every constant in a config file"). Units are the edge
// units of the TOML file (mm, mm/min, mm/s^2, kPa, GPa, degrees, grams-force, Hz) and the
// names carry them; the models convert to SI when they are built.
//
// TOML keys (parsed by world_config_from_toml, sim/world_config_toml.hpp). The table is
// normally `[simulator]`. Every key is optional; the keys (name, type, unit, range, default,
// doc) are listed once (world_config_keys.hpp; world_key_tables()) and printed in
// docs/configuration-reference.md. The structs below take their defaults from them, but for
// the arrays that are not one number repeated (and the actuators', default_actuators_config()),
// which the keys' texts show.
//
// With the defaults the robot held at theta_L = 60 deg, delta = 0 has its tip at about
// (95, 40, 40) mm in S; the phantom's untilted surface touches the tip sphere at stage
// Z ~ 23.5 mm; the sample point under the tip is p_K_xy = p_ST_xy - origin_xy - MPos_xy.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "palp/core/robot_parameters.hpp"
#include "palp/devices/sim/clock.hpp"
#include "palp/devices/sim/world_config_keys.hpp"

namespace palp::devices::sim {

using Array3 = std::array<double, 3>;

struct ClockConfig {
  ClockMode mode = ClockMode::kInstant;  // world_keys::kClockMode ("instant")
  double factor = world_keys::kClockFactor.fallback;
};

// One GRBL-driven three-axis device: the XYZ stage or the robot's actuation unit.
struct AxesConfig {
  Array3 min_mm{0.0, 0.0, 0.0};
  Array3 max_mm{100.0, 50.0, 40.0};
  Array3 max_rate_mm_per_min{3000.0, 3000.0, 1200.0};
  Array3 acceleration_mm_per_s2{200.0, 200.0, 100.0};
  Array3 initial_mm{50.0, 25.0, 0.0};
  Array3 home_mm = config::fallback_array<3>(world_keys::kHome);
  double homing_feed_mm_per_min = 1000.0;
  bool homing_enabled = world_keys::kHomingEnabled.fallback_bool();
  bool soft_limits = world_keys::kSoftLimits.fallback_bool();
  // Motion takes this many times longer than the rates and accelerations above say (the
  // host build of GRBL runs its steppers slower than real time); dwells are not scaled.
  double motion_time_scale = world_keys::kTimeScale.fallback;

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
  double relative_std = world_keys::kRelStd.fallback;
  double correlation_mm = world_keys::kCorrelation.fallback;
  int modes = world_keys::kModes.fallback_int();
  std::uint64_t seed = static_cast<std::uint64_t>(world_keys::kSeed.fallback);  // simulator.seed's
};

// The shape of the phantom's top (world_keys::kSurface).
enum class SurfaceShape { kPlane, kCylinder, kDome };
const char* to_string(SurfaceShape shape);  // "plane", "cylinder", "dome"
// Throws std::invalid_argument for another name.
SurfaceShape parse_surface_shape(std::string_view name);

struct PhantomConfig {
  Array3 origin_mm = config::fallback_array<3>(world_keys::kOrigin);
  std::array<double, 2> size_mm{90.0, 35.0};
  double thickness_mm = world_keys::kThickness.fallback;
  double tilt_x_deg = world_keys::kTiltX.fallback;
  double tilt_y_deg = world_keys::kTiltY.fallback;
  double yaw_deg = world_keys::kYaw.fallback;
  SurfaceShape surface = SurfaceShape::kPlane;  // world_keys::kSurface ("plane")
  double surface_radius_mm = world_keys::kSurfaceRadius.fallback;
  double youngs_modulus_kpa = world_keys::kModulus.fallback;
  double poisson_ratio = world_keys::kPoisson.fallback;
  double friction_coefficient = world_keys::kFriction.fallback;
  double friction_velocity_mm_per_s = world_keys::kFrictionV.fallback;
  double thin_layer_chi_max = world_keys::kChiMax.fallback;
  ModulusFieldConfig modulus_field;
  std::vector<InclusionConfig> inclusions;

  void validate(const std::string& prefix) const;
};

struct RobotMountConfig {
  Array3 rpy_deg{0.0, -90.0, 0.0};
  Array3 translation_mm{52.8, -40.0, -47.3};
};

struct RobotConfig {
  double length_mm = world_keys::kLength.fallback;
  double pitch_radius_mm = world_keys::kPitch.fallback;
  double youngs_modulus_gpa = world_keys::kE.fallback;
  double backbone_outer_diameter_mm = world_keys::kOd.fallback;
  double backbone_inner_diameter_mm = world_keys::kId.fallback;
  double kappa = world_keys::kKappa.fallback;
  double theta_c_deg = world_keys::kThetaC.fallback;
  double tip_radius_mm = world_keys::kTip.fallback;
  RobotMountConfig mount;

  // The TRUE robot's parameters in SI (core's RobotParameters).
  core::RobotParameters parameters() const;
  void validate(const std::string& prefix) const;
};

struct LoadCellConfig {
  double rate_hz = world_keys::kRate.fallback;
  double latency_ms = world_keys::kLatency.fallback;
  int adc_bits = world_keys::kAdcBits.fallback_int();
  Array3 gain_g_per_count = config::fallback_array<3>(world_keys::kGain);
  Array3 offset_counts = config::fallback_array<3>(world_keys::kOffset);
  double pretension_g = world_keys::kPretension.fallback;

  void validate(const std::string& prefix) const;
};

struct NoiseConfig {
  double load_cell_g = world_keys::kNoiseG.fallback;
  double drift_g = world_keys::kDrift.fallback;
  double drift_period_s = world_keys::kDriftPeriod.fallback;
  std::uint64_t seed = static_cast<std::uint64_t>(world_keys::kSeed.fallback) + 1;  // simulator.seed + 1

  void validate(const std::string& prefix) const;
};

struct WorldConfig {
  std::uint64_t seed = static_cast<std::uint64_t>(world_keys::kSeed.fallback);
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

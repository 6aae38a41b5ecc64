#include "palp/devices/sim/world_config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/motion_limits.hpp"
#include "palp/devices/sim/phantom_surface.hpp"

namespace palp::devices::sim {
namespace {

using core::ConfigError;

void require(bool ok, const std::string& key, const std::string& reason) {
  if (!ok) throw ConfigError(key, reason);
}
bool finite(double v) { return std::isfinite(v); }
void positive(double v, const std::string& key) {
  require(finite(v) && v > 0.0, key, fmt::format("must be > 0, got {}", v));
}
void non_negative(double v, const std::string& key) {
  require(finite(v) && v >= 0.0, key, fmt::format("must be >= 0, got {}", v));
}
void in_range(double v, double lo, double hi, const std::string& key) {
  require(finite(v) && v >= lo && v <= hi, key, fmt::format("must be in [{}, {}], got {}", lo, hi, v));
}
void all_finite(const Array3& a, const std::string& key) {
  for (double v : a) require(finite(v), key, "must be finite numbers");
}
// The lower bounds below keep the models' arithmetic finite: sin(t / period) of a vanishing
// period, v / sqrt(v^2 + v0^2) at rest for a vanishing v0, and a modulus field's wave numbers
// 1 / correlation all overflow to NaN long before such values would mean anything.
void at_least(double v, double lo, const std::string& key) {
  require(finite(v) && v >= lo, key, fmt::format("must be at least {}, got {}", lo, v));
}
void all_in_range(const Array3& a, double lo, double hi, const std::string& key) {
  for (double v : a) in_range(v, lo, hi, key);
}

}  // namespace

const char* to_string(SurfaceShape shape) {
  switch (shape) {
    case SurfaceShape::kCylinder: return "cylinder";
    case SurfaceShape::kDome: return "dome";
    case SurfaceShape::kPlane: break;
  }
  return "plane";
}

SurfaceShape parse_surface_shape(std::string_view name) {
  for (const SurfaceShape s : {SurfaceShape::kPlane, SurfaceShape::kCylinder, SurfaceShape::kDome}) {
    if (name == to_string(s)) return s;
  }
  throw std::invalid_argument(fmt::format("unknown surface \"{}\" (plane, cylinder or dome)", name));
}

AxesConfig default_stage_config() { return AxesConfig{}; }

AxesConfig default_actuators_config() {
  AxesConfig c;
  c.min_mm = {-6.0, -6.0, -6.0};
  c.max_mm = {6.0, 6.0, 6.0};
  c.max_rate_mm_per_min = {600.0, 600.0, 600.0};
  c.acceleration_mm_per_s2 = {100.0, 100.0, 100.0};
  c.initial_mm = {0.0, 0.0, 0.0};
  c.home_mm = {0.0, 0.0, 0.0};
  c.homing_feed_mm_per_min = 300.0;
  return c;
}

void AxesConfig::validate(const std::string& p) const {
  all_in_range(min_mm, -kGrblMaxPositionMm, kGrblMaxPositionMm, p + ".min_mm");
  all_in_range(max_mm, -kGrblMaxPositionMm, kGrblMaxPositionMm, p + ".max_mm");
  all_finite(initial_mm, p + ".initial_mm");
  all_finite(home_mm, p + ".home_mm");
  all_in_range(max_rate_mm_per_min, kGrblMinFeedMmPerMin, kGrblMaxFeedMmPerMin, p + ".max_rate_mm_per_min");
  all_in_range(acceleration_mm_per_s2, kGrblMinAccelerationMmPerS2, kGrblMaxAccelerationMmPerS2,
               p + ".acceleration_mm_per_s2");
  for (int i = 0; i < 3; ++i) {
    require(max_mm[i] > min_mm[i], p + ".max_mm",
            fmt::format("axis {} max {} must exceed min {}", i, max_mm[i], min_mm[i]));
    require(initial_mm[i] >= min_mm[i] && initial_mm[i] <= max_mm[i], p + ".initial_mm",
            fmt::format("axis {} value {} outside travel [{}, {}]", i, initial_mm[i], min_mm[i], max_mm[i]));
    require(home_mm[i] >= min_mm[i] && home_mm[i] <= max_mm[i], p + ".home_mm",
            fmt::format("axis {} value {} outside travel [{}, {}]", i, home_mm[i], min_mm[i], max_mm[i]));
  }
  in_range(homing_feed_mm_per_min, kGrblMinFeedMmPerMin, kGrblMaxFeedMmPerMin, p + ".homing_feed_mm_per_min");
  in_range(motion_time_scale, 1.0, 100.0, p + ".motion_time_scale");
}

void PhantomConfig::validate(const std::string& p) const {
  all_finite(origin_mm, p + ".origin_mm");
  positive(size_mm[0], p + ".size_mm");
  positive(size_mm[1], p + ".size_mm");
  positive(thickness_mm, p + ".thickness_mm");
  in_range(tilt_x_deg, -30.0, 30.0, p + ".tilt_x_deg");
  in_range(tilt_y_deg, -30.0, 30.0, p + ".tilt_y_deg");
  positive(youngs_modulus_kpa, p + ".youngs_modulus_kpa");
  in_range(poisson_ratio, 0.0, 0.5, p + ".poisson_ratio");
  non_negative(friction_coefficient, p + ".friction_coefficient");
  at_least(friction_velocity_mm_per_s, 1e-6, p + ".friction_velocity_mm_per_s");
  positive(thin_layer_chi_max, p + ".thin_layer_chi_max");
  in_range(modulus_field.relative_std, 0.0, 0.3, p + ".modulus_field.relative_std");
  at_least(modulus_field.correlation_mm, 0.01, p + ".modulus_field.correlation_mm");
  require(modulus_field.modes >= 1 && modulus_field.modes <= 4096, p + ".modulus_field.modes",
          fmt::format("must be in [1, 4096], got {}", modulus_field.modes));
  in_range(yaw_deg, -360.0, 360.0, p + ".yaw_deg");
  positive(surface_radius_mm, p + ".surface_radius_mm");
  // A curved top must cover the whole footprint: R beyond its farthest point from the centre.
  if (surface != SurfaceShape::kPlane) {
    const bool dome = surface == SurfaceShape::kDome;
    const double reach_mm = dome ? std::hypot(size_mm[0] / 2, size_mm[1] / 2) : size_mm[0] / 2;
    require(surface_radius_mm > reach_mm, p + ".surface_radius_mm",
            fmt::format("{} mm is too small for the sample: a {} must reach {:g} mm from the centre ({})",
                        surface_radius_mm, to_string(surface), reach_mm,
                        dome ? "the half-diagonal" : "half of size_mm[0]"));
  }
  // The top must stay above the bottom over the whole footprint.
  const PhantomSurface top(*this);
  const double lowest_mm = core::m_to_mm(top.lowest_corner_height_m());
  if (surface == SurfaceShape::kPlane) {
    require(lowest_mm > 0.0, p + ".tilt_x_deg",
            fmt::format("the tilted surface leaves the block (rise {} mm >= thickness {} mm)",
                        thickness_mm - lowest_mm, thickness_mm));
  } else {
    require(lowest_mm > 0.0, p + ".surface_radius_mm",
            fmt::format(
                "{} mm: the curved, tilted surface leaves the block (it falls {:g} mm >= thickness {} mm)",
                surface_radius_mm, thickness_mm - lowest_mm, thickness_mm));
  }
  for (std::size_t i = 0; i < inclusions.size(); ++i) {
    const auto& b = inclusions[i];
    const std::string k = fmt::format("{}.inclusions[{}]", p, i);
    positive(b.diameter_mm, k + ".diameter_mm");
    non_negative(b.depth_mm, k + ".depth_mm");
    const double r = b.diameter_mm / 2;
    require(
        finite(b.x_mm) && b.x_mm - r >= 0 && b.x_mm + r <= size_mm[0], k + ".x_mm",
        fmt::format("ball [{}, {}] must lie inside the block [0, {}]", b.x_mm - r, b.x_mm + r, size_mm[0]));
    require(
        finite(b.y_mm) && b.y_mm - r >= 0 && b.y_mm + r <= size_mm[1], k + ".y_mm",
        fmt::format("ball [{}, {}] must lie inside the block [0, {}]", b.y_mm - r, b.y_mm + r, size_mm[1]));
    // The ball lies along the top's normal at its place (phantom.hpp): its bottom is
    // (depth + r) n_z + r below the top there.
    const double bx = core::mm_to_m(b.x_mm), by = core::mm_to_m(b.y_mm);
    const double local_thickness = core::m_to_mm(top.height_m(bx, by));
    const double reach = (b.depth_mm + r) * top.normal_K(bx, by).z() + r;
    require(
        reach <= local_thickness, k + ".depth_mm",
        fmt::format("depth + diameter = {} mm (reaching {:g} mm down) exceeds the local thickness {:g} mm",
                    b.depth_mm + b.diameter_mm, reach, local_thickness));
  }
}

core::RobotParameters RobotConfig::parameters() const {
  core::RobotParameters rp = core::table_ii_parameters();
  rp.length_m = core::mm_to_m(length_mm);
  rp.pitch_radius_m = core::mm_to_m(pitch_radius_mm);
  rp.youngs_modulus_primary_pa = core::gpa_to_pa(youngs_modulus_gpa);
  rp.youngs_modulus_secondary_pa = core::gpa_to_pa(youngs_modulus_gpa);
  rp.outer_diameter_primary_m = core::mm_to_m(backbone_outer_diameter_mm);
  rp.inner_diameter_primary_m = core::mm_to_m(backbone_inner_diameter_mm);
  rp.outer_diameter_secondary_m = core::mm_to_m(backbone_outer_diameter_mm);
  rp.inner_diameter_secondary_m = core::mm_to_m(backbone_inner_diameter_mm);
  rp.kappa = kappa;
  rp.theta_c_rad = core::deg_to_rad(theta_c_deg);
  return rp;
}

void RobotConfig::validate(const std::string& p) const {
  positive(length_mm, p + ".length_mm");
  positive(pitch_radius_mm, p + ".pitch_radius_mm");
  positive(youngs_modulus_gpa, p + ".youngs_modulus_gpa");
  positive(backbone_outer_diameter_mm, p + ".backbone_outer_diameter_mm");
  require(finite(backbone_inner_diameter_mm) && backbone_inner_diameter_mm >= 0 &&
              backbone_inner_diameter_mm < backbone_outer_diameter_mm,
          p + ".backbone_inner_diameter_mm",
          fmt::format("must be in [0, outer diameter {}), got {}", backbone_outer_diameter_mm,
                      backbone_inner_diameter_mm));
  positive(kappa, p + ".kappa");
  in_range(theta_c_deg, -90.0, 90.0, p + ".theta_c_deg");
  positive(tip_radius_mm, p + ".tip_radius_mm");
  all_finite(mount.rpy_deg, p + ".mount.rpy_deg");
  all_finite(mount.translation_mm, p + ".mount.translation_mm");
}

void LoadCellConfig::validate(const std::string& p) const {
  in_range(rate_hz, kLoadCellMinRateHz, kLoadCellMaxRateHz, p + ".rate_hz");
  in_range(latency_ms, 0.0, 1000.0, p + ".latency_ms");
  require(adc_bits >= 8 && adc_bits <= 24, p + ".adc_bits",
          fmt::format("must be in [8, 24], got {}", adc_bits));
  for (double g : gain_g_per_count)
    require(finite(g) && g != 0.0, p + ".gain_g_per_count", "must be finite and non-zero");
  all_finite(offset_counts, p + ".offset_counts");
  require(finite(pretension_g), p + ".pretension_g", "must be finite");
}

void NoiseConfig::validate(const std::string& p) const {
  non_negative(load_cell_g, p + ".load_cell_g");
  non_negative(drift_g, p + ".drift_g");
  at_least(drift_period_s, 1.0, p + ".drift_period_s");
}

void WorldConfig::validate(const std::string& p) const {
  in_range(clock.factor, kMinClockFactor, kMaxClockFactor, p + ".clock.factor");
  stage.validate(p + ".stage");
  actuators.validate(p + ".actuators");
  phantom.validate(p + ".phantom");
  robot.validate(p + ".robot");
  load_cells.validate(p + ".load_cells");
  noise.validate(p + ".noise");
}

WorldConfig paper_world_config() {
  WorldConfig c;
  c.phantom.inclusions = {
      {20.0, 17.5, 6.34, 0.5},
      {45.0, 17.5, 9.51, 0.5},
      {70.0, 17.5, 12.69, 0.5},
  };
  return c;
}

}  // namespace palp::devices::sim

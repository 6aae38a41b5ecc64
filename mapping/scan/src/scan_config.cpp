#include "palp/mapping/scan/scan_config.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "palp/config/config_file.hpp"
#include "palp/config/strict_table.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/devices/sim/world_config_toml.hpp"
#include "palp/devices/uri.hpp"
#include "palp/mapping/scan/adaptive_config.hpp"
#include "palp/mapping/scan/registration_lattice.hpp"

namespace palp::scan {

namespace {

using config::Range;
using config::StrictTable;
using core::ConfigError;

// Rounding slack when counting grid points (80 mm / 0.1 mm must give 801, not 800).
constexpr double kGridTolerance = 1e-9;

// In floating point, so that any size can be checked before it is turned into an int.
double grid_count_exact(double size_mm, double step_mm) {
  return std::floor(size_mm / step_mm + kGridTolerance) + 1.0;
}

int grid_count(double size_mm, double step_mm) {
  return static_cast<int>(grid_count_exact(size_mm, step_mm));
}

const Range kPosition{-devices::kGrblMaxPositionMm, devices::kGrblMaxPositionMm};
const Range kFeed{devices::kGrblMinFeedMmPerMin, devices::kGrblMaxFeedMmPerMin};
const Range kAcceleration{devices::kGrblMinAccelerationMmPerS2, devices::kGrblMaxAccelerationMmPerS2};

// A distance the stage is asked to move in one go: a step below its resolution is no move at
// all (a contact search in such steps would never advance).
void require_resolvable(const StrictTable& t, const char* name, double mm) {
  if (mm < kStageResolutionMm) {
    throw ConfigError(t.key(name), fmt::format("{:g} mm is below the stage's resolution of {:g} mm", mm,
                                               kStageResolutionMm));
  }
}

// Text shown in listings, image titles and terminals, where a control character would act
// (an escape sequence) or vanish (NUL). Notes may hold tabs and line breaks.
std::string plain_text(StrictTable& t, const char* name, bool multiline) {
  const std::string text = t.string(name, "");
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    unsigned code = c;
    bool control = c < 0x20 || c == 0x7f;
    // C1 controls U+0080..U+009F (TOML text is valid UTF-8: C2 80..C2 9F).
    if (c == 0xc2 && i + 1 < text.size()) {
      const auto next = static_cast<unsigned char>(text[i + 1]);
      if (next >= 0x80 && next <= 0x9f) {
        control = true;
        code = next;
      }
    }
    if (multiline && (c == '\t' || c == '\n')) control = false;
    if (control) {
      throw ConfigError(t.key(name),
                        fmt::format("must not contain a control character (U+{:04X} at byte {}){}", code, i,
                                    multiline ? "; tabs and line breaks are allowed" : ""));
    }
  }
  return text;
}

DevicesConfig read_devices(StrictTable t, int& simulated_count) {
  DevicesConfig d;
  simulated_count = 0;
  std::string first_real;
  for (auto [name, uri] : {std::pair{"stage", &d.stage}, std::pair{"actuators", &d.actuators},
                           std::pair{"loadcells", &d.loadcells}}) {
    *uri = t.string(name, "sim");
    devices::DeviceUri parsed;
    try {
      parsed = devices::parse_device_uri(*uri);
    } catch (const ConfigError& e) {
      throw ConfigError(t.key(name), e.what());
    }
    if (parsed.scheme == devices::DeviceUri::Scheme::kSim) {
      ++simulated_count;
    } else if (first_real.empty()) {
      first_real = name;
    }
  }
  d.named = t.present();
  t.finish();
  d.simulated = simulated_count == 3;
  if (simulated_count != 0 && simulated_count != 3) {
    throw ConfigError(t.key(first_real),
                      "cannot mix real devices with the in-process simulator: name all three "
                      "devices, or none");
  }
  return d;
}

StageLimits read_stage(StrictTable t, const std::optional<devices::sim::WorldConfig>& world,
                       bool stage_simulated, bool* reset_on_connect) {
  *reset_on_connect = t.boolean("reset_on_connect").value_or(false);
  if (stage_simulated) {
    // The simulated stage's travel and rates are the world's: one place to set them.
    for (const char* limit : {"min_mm", "max_mm", "max_rate_mm_per_min", "acceleration_mm_per_s2"}) {
      if (t.has(limit)) {
        throw ConfigError(t.key(limit),
                          "not allowed with the simulated stage (devices.stage = \"sim\"): "
                          "set simulator.stage instead");
      }
    }
  }
  StageLimits s;
  if (world) {
    s.min_mm = world->stage.min_mm;
    s.max_mm = world->stage.max_mm;
    s.max_rate_mm_per_min = world->stage.max_rate_mm_per_min;
    s.acceleration_mm_per_s2 = world->stage.acceleration_mm_per_s2;
    if (!t.present() || stage_simulated) {
      t.finish();
      return s;
    }
  }
  const bool need = !world;
  if (need) {
    s.min_mm = t.required_numbers<3>("min_mm", kPosition);
    s.max_mm = t.required_numbers<3>("max_mm", kPosition);
  } else {
    s.min_mm = t.numbers<3>("min_mm", kPosition).value_or(s.min_mm);
    s.max_mm = t.numbers<3>("max_mm", kPosition).value_or(s.max_mm);
  }
  s.max_rate_mm_per_min = t.numbers<3>("max_rate_mm_per_min", kFeed).value_or(s.max_rate_mm_per_min);
  s.acceleration_mm_per_s2 =
      t.numbers<3>("acceleration_mm_per_s2", kAcceleration).value_or(s.acceleration_mm_per_s2);
  t.finish();
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(s.max_mm[i] > s.min_mm[i])) {
      throw ConfigError(
          fmt::format("{}[{}]", t.key("max_mm"), i),
          fmt::format("must be above stage.min_mm[{}] ({:g}), got {:g}", i, s.min_mm[i], s.max_mm[i]));
    }
  }
  return s;
}

LoadCellCalibration read_loadcells(StrictTable t, const std::optional<devices::sim::WorldConfig>& world) {
  LoadCellCalibration c;
  if (world) {
    c.rate_hz = world->load_cells.rate_hz;
    c.latency_ms = world->load_cells.latency_ms;
    c.gain_g_per_count = world->load_cells.gain_g_per_count;
    c.offset_counts = world->load_cells.offset_counts;
  }
  c.rate_hz = t.number("rate_hz", c.rate_hz, {devices::kLoadCellMinRateHz, devices::kLoadCellMaxRateHz});
  c.latency_ms = t.number("latency_ms", c.latency_ms, {0.0, 1000.0});
  if (world) {
    c.gain_g_per_count = t.numbers<3>("gain_g_per_count", Range::any()).value_or(c.gain_g_per_count);
    c.offset_counts = t.numbers<3>("offset_counts", Range::any()).value_or(c.offset_counts);
  } else {
    c.gain_g_per_count = t.required_numbers<3>("gain_g_per_count", Range::any());
    c.offset_counts = t.required_numbers<3>("offset_counts", Range::any());
  }
  t.finish();
  for (std::size_t i = 0; i < 3; ++i) {
    if (c.gain_g_per_count[i] == 0.0) {
      throw ConfigError(fmt::format("{}[{}]", t.key("gain_g_per_count"), i), "must not be zero");
    }
  }
  return c;
}

// Physical ranges of the robot's build, wide enough for any continuum robot of this kind
// (the paper's: L = 50 mm, r = 3 mm, NiTi tubes of 0.889 / 0.762 mm, E = 62 GPa), so that a
// typing error (a length of 1e300 mm, a modulus in Pa instead of GPa) is refused with its key.
// Up to 1 m of backbone: a longer one of such tubes buckles under its own actuation forces.
const Range kRobotLengthMm{1.0, 1000.0};
// The backbones' circle: within a 0.1 mm to 100 mm radius of the primary backbone.
const Range kPitchRadiusMm{0.1, 100.0};
// Tube diameters up to 20 mm; the inner one may be as thin as a wire's bore.
const Range kTubeDiameterMm{0.0, 20.0, true, false};
// Young's moduli up to 1200 GPa, diamond's: no backbone material is stiffer.
const Range kYoungsModulusGpa{0.0, 1200.0, true, false};
// The calibration gain of Eqs. (32)-(33) is near 1 (the paper's rig: 1.169); the model
// refuses values outside [0.5, 2], and the key says so before it.
const Range kKappa{0.5, 2.0};

RobotSetup read_robot(StrictTable t) {
  RobotSetup r;
  core::RobotParameters& p = r.parameters;
  const auto mm = [&](const char* name, double& field_m, Range range) {
    field_m = core::mm_to_m(t.number(name, core::m_to_mm(field_m), range));
  };
  mm("length_mm", p.length_m, kRobotLengthMm);
  mm("pitch_radius_mm", p.pitch_radius_m, kPitchRadiusMm);
  p.division_angle_rad = core::deg_to_rad(
      t.number("division_angle_deg", core::rad_to_deg(p.division_angle_rad), {0.0, 180.0, true, true}));
  p.youngs_modulus_primary_pa = core::gpa_to_pa(t.number(
      "youngs_modulus_primary_gpa", core::pa_to_gpa(p.youngs_modulus_primary_pa), kYoungsModulusGpa));
  p.youngs_modulus_secondary_pa = core::gpa_to_pa(t.number(
      "youngs_modulus_secondary_gpa", core::pa_to_gpa(p.youngs_modulus_secondary_pa), kYoungsModulusGpa));
  mm("outer_diameter_primary_mm", p.outer_diameter_primary_m, kTubeDiameterMm);
  mm("inner_diameter_primary_mm", p.inner_diameter_primary_m, kTubeDiameterMm);
  mm("outer_diameter_secondary_mm", p.outer_diameter_secondary_m, kTubeDiameterMm);
  mm("inner_diameter_secondary_mm", p.inner_diameter_secondary_m, kTubeDiameterMm);
  p.kappa = t.number("kappa", p.kappa, kKappa);
  p.theta_c_rad = core::deg_to_rad(t.number("theta_c_deg", core::rad_to_deg(p.theta_c_rad), {-90.0, 90.0}));
  p.theta_L_min_rad = core::deg_to_rad(
      t.number("theta_l_min_deg", core::rad_to_deg(p.theta_L_min_rad), {0.0, 90.0, false, true}));
  if (p.inner_diameter_primary_m >= p.outer_diameter_primary_m) {
    throw ConfigError(t.key("inner_diameter_primary_mm"), "must be below robot.outer_diameter_primary_mm");
  }
  if (p.inner_diameter_secondary_m >= p.outer_diameter_secondary_m) {
    throw ConfigError(t.key("inner_diameter_secondary_mm"),
                      "must be below robot.outer_diameter_secondary_mm");
  }
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(t.prefix(), e.what());
  }

  if (const toml::node* n = t.node("configuration")) {
    if (const auto text = n->value_exact<std::string>()) {
      if (*text != "auto") {
        throw ConfigError(
            t.key("configuration"),
            fmt::format("must be \"auto\" or a table with theta_deg and delta_deg, got \"{}\"", *text));
      }
    } else if (const toml::table* ct = n->as_table()) {
      StrictTable c(ct, t.key("configuration"));
      const double theta_deg = c.required_number("theta_deg", {0.0, 180.0});
      const double delta_deg = c.required_number("delta_deg", {-360.0, 360.0});
      c.finish();
      if (std::abs(theta_deg - 90.0) < 2.0) {
        throw ConfigError(
            c.key("theta_deg"),
            fmt::format("{:g} is within 2 deg of the straight configuration (90), where only one "
                        "force direction is sensible",
                        theta_deg));
      }
      r.configuration = core::Configuration{core::deg_to_rad(theta_deg), core::deg_to_rad(delta_deg)};
      try {
        core::validate_configuration(p, *r.configuration);
      } catch (const std::invalid_argument& e) {
        throw ConfigError(c.key("theta_deg"), e.what());
      }
    } else {
      throw ConfigError(t.key("configuration"),
                        fmt::format("must be \"auto\" or a table, got {}", config::type_name(*n)));
    }
  }
  t.finish();
  return r;
}

GeometryConfig read_geometry(StrictTable t, const std::optional<devices::sim::WorldConfig>& world) {
  GeometryConfig g;
  const Range angle{-360.0, 360.0};
  if (world) {
    g.stage_rpy_deg = t.numbers<3>("stage_rpy_deg", angle).value_or(world->robot.mount.rpy_deg);
    g.stage_origin_mm =
        t.numbers<3>("stage_origin_mm", kPosition).value_or(world->robot.mount.translation_mm);
  } else {
    g.stage_rpy_deg = t.required_numbers<3>("stage_rpy_deg", angle);
    g.stage_origin_mm = t.required_numbers<3>("stage_origin_mm", kPosition);
  }
  if (const auto n = t.numbers<3>("contact_normal", Range::any())) {
    const core::Vector3 v((*n)[0], (*n)[1], (*n)[2]);
    if (!(v.norm() > 1e-9)) throw ConfigError(t.key("contact_normal"), "must not be the zero vector");
    g.contact_normal_B = v.normalized();
  } else {
    // The sample's top face looks along +Z_S (stage +Z presses it into the tip).
    g.contact_normal_B = g.R_BS() * core::Vector3::UnitZ();
  }
  t.finish();
  return g;
}

// `in_stage_frame` false: the region is the sample's (a registration), checked against the
// travel once the registration is known (check_region_in_travel).
RegionConfig read_region(StrictTable t, const StageLimits& stage, bool in_stage_frame) {
  RegionConfig r;
  // Within the travel's own bound, in stage or in sample coordinates.
  r.origin_mm = t.required_numbers<2>("origin_mm", kPosition);
  // No wider than the widest travel a stage may have (+-100 m), in either frame.
  r.size_mm = t.required_numbers<2>("size_mm", Range::non_negative(2.0 * devices::kGrblMaxPositionMm));
  r.step_mm = t.number("step_mm", r.step_mm, {0.05, 50.0});
  r.safe_z_mm = t.required_number("safe_z_mm", Range::any());
  t.finish();
  static constexpr const char* kAxis[] = {"x", "y"};
  std::array<double, 2> count{};
  for (std::size_t i = 0; i < 2; ++i) {
    const double lo = r.origin_mm[i];
    count[i] = grid_count_exact(r.size_mm[i], r.step_mm);
    if (!in_stage_frame) {
      // Bounded as a travel would bound it, so that the counts below fit a long long.
      if (count[i] > static_cast<double>(kMaxGridPoints))
        count[i] = static_cast<double>(kMaxGridPoints) + 1.0;
      continue;
    }
    const double hi = lo + (count[i] - 1.0) * r.step_mm;
    if (lo < stage.min_mm[i] || lo > stage.max_mm[i]) {
      throw ConfigError(fmt::format("{}[{}]", t.key("origin_mm"), i),
                        fmt::format("{} = {:g} mm is outside the stage's travel [{:g}, {:g}] mm", kAxis[i],
                                    lo, stage.min_mm[i], stage.max_mm[i]));
    }
    if (hi > stage.max_mm[i]) {
      throw ConfigError(
          fmt::format("{}[{}]", t.key("size_mm"), i),
          fmt::format("the region reaches {} = {:g} mm, beyond the stage's travel [{:g}, {:g}] mm", kAxis[i],
                      hi, stage.min_mm[i], stage.max_mm[i]));
    }
  }
  // Inside a bounded travel at a bounded step, each count fits a long long, and so does nx * ny.
  const auto nx = static_cast<long long>(count[0]);
  const auto ny = static_cast<long long>(count[1]);
  if (nx * ny > kMaxGridPoints) {
    throw ConfigError(
        t.key("size_mm"),
        fmt::format("{} x {} = {} grid points, more than the maximum of {} (a smaller region or a "
                    "larger region.step_mm)",
                    nx, ny, nx * ny, kMaxGridPoints));
  }
  if (r.safe_z_mm < stage.min_mm[2] || r.safe_z_mm > stage.max_mm[2]) {
    throw ConfigError(t.key("safe_z_mm"),
                      fmt::format("{:g} mm is outside the stage's Z travel [{:g}, {:g}] mm", r.safe_z_mm,
                                  stage.min_mm[2], stage.max_mm[2]));
  }
  return r;
}

// Forces the probe acts on: up to 10 kg, beyond the load cells of a tissue probe (a few kg)
// and far beyond what tissue takes; a limit above them would never stop anything.
const Range kProbeForceG{0.0, 10000.0, true, false};

ProbeConfig read_probe(StrictTable t, const StageLimits& stage) {
  ProbeConfig p;
  p.clearance_mm = t.number("clearance_mm", p.clearance_mm, {0.0, 50.0, true, false});
  require_resolvable(t, "clearance_mm", p.clearance_mm);
  p.approach_feed_mm_per_min = t.number("approach_feed_mm_per_min", p.approach_feed_mm_per_min, kFeed);
  p.approach_step_mm = t.number("approach_step_mm", p.approach_step_mm, Range::positive());
  require_resolvable(t, "approach_step_mm", p.approach_step_mm);
  p.search_range_mm = t.number("search_range_mm", p.search_range_mm, {0.0, 100.0, true, false});
  require_resolvable(t, "search_range_mm", p.search_range_mm);
  p.contact_threshold_g = t.number("contact_threshold_g", p.contact_threshold_g, kProbeForceG);
  p.depth_mm = t.number("depth_mm", p.depth_mm, {0.0, 5.0, true, false});
  require_resolvable(t, "depth_mm", p.depth_mm);
  p.settle_s = t.number("settle_s", p.settle_s, {0.0, 60.0});
  p.readings = t.integer("readings", p.readings, 1, 1000);
  p.safety_force_limit_g = t.number("safety_force_limit_g", p.safety_force_limit_g, kProbeForceG);
  p.on_safety_limit = t.choice("on_safety_limit", "skip", {"skip", "abort"}) == "abort" ? SafetyPolicy::kAbort
                                                                                        : SafetyPolicy::kSkip;
  p.jog_force_limit_g = t.number(
      "jog_force_limit_g", std::min(kDefaultJogForceLimitG, p.safety_force_limit_g / 2.0), Range::positive());
  t.finish();
  if (p.approach_feed_mm_per_min > stage.max_rate_mm_per_min[2]) {
    throw ConfigError(t.key("approach_feed_mm_per_min"),
                      fmt::format("{:g} is above the stage's Z max rate {:g} mm/min",
                                  p.approach_feed_mm_per_min, stage.max_rate_mm_per_min[2]));
  }
  if (p.approach_step_mm > p.clearance_mm) {
    throw ConfigError(t.key("approach_step_mm"),
                      fmt::format("{:g} mm is larger than probe.clearance_mm ({:g} mm)", p.approach_step_mm,
                                  p.clearance_mm));
  }
  if (p.jog_force_limit_g > p.safety_force_limit_g) {
    throw ConfigError(t.key("jog_force_limit_g"),
                      fmt::format("must be at most probe.safety_force_limit_g ({:g} g), got {:g}",
                                  p.safety_force_limit_g, p.jog_force_limit_g));
  }
  if (p.safety_force_limit_g <= p.contact_threshold_g) {
    throw ConfigError(t.key("safety_force_limit_g"),
                      fmt::format("{:g} g must be above probe.contact_threshold_g ({:g} g)",
                                  p.safety_force_limit_g, p.contact_threshold_g));
  }
  return p;
}

TareConfig read_tare(StrictTable t) {
  TareConfig c;
  const std::string policy = t.choice("policy", "every_row", {"every_point", "every_row", "once", "never"});
  c.policy = policy == "every_point" ? TarePolicy::kEveryPoint
             : policy == "every_row" ? TarePolicy::kEveryRow
             : policy == "once"      ? TarePolicy::kOnce
                                     : TarePolicy::kNever;
  c.readings = t.integer("readings", c.readings, 1, 1000);
  t.finish();
  return c;
}

SessionConfig read_session(StrictTable t) {
  SessionConfig s;
  s.operator_name = plain_text(t, "operator", false);
  s.sample_name = plain_text(t, "sample", false);
  s.notes = plain_text(t, "notes", true);
  const std::string strategy = t.choice("strategy", "raster", {"raster", "adaptive", "continuous"});
  s.strategy = strategy == "adaptive"     ? Strategy::kAdaptive
               : strategy == "continuous" ? Strategy::kContinuous
                                          : Strategy::kRaster;
  s.max_hold_s = t.number("max_hold_s", s.max_hold_s, Range{0.0, kMaxHoldLimitS});
  t.finish();
  return s;
}

ContinuousConfig read_continuous(StrictTable t, const RegionConfig& region, const StageLimits& stage,
                                 Strategy strategy) {
  ContinuousConfig c;
  // The slide is one feed move of X and Y: GRBL refuses a feed below its floor of 1 mm/min
  // (after the registration, on every resume again), and the stage slides no faster than its
  // X/Y max rate. Left out, the default is capped at that rate; given, a speed outside the
  // two is refused here.
  const double xy_rate_mm_per_min = std::min(stage.max_rate_mm_per_min[0], stage.max_rate_mm_per_min[1]);
  const double stage_cap_mm_per_s = core::per_min_to_per_s(xy_rate_mm_per_min);
  const Range speed{core::per_min_to_per_s(devices::kGrblMinFeedMmPerMin), kMaxSlidingSpeedMmPerS};
  if (const auto given = t.number("speed_mm_per_s", speed)) {
    if (*given > stage_cap_mm_per_s) {
      throw ConfigError(
          t.key("speed_mm_per_s"),
          fmt::format("must be at most the stage's X/Y max rate ({:g} mm/min = {:g} mm/s), got {:g}",
                      xy_rate_mm_per_min, stage_cap_mm_per_s, *given));
    }
    c.speed_mm_per_s = *given;
  } else {
    c.speed_mm_per_s = std::min(c.speed_mm_per_s, stage_cap_mm_per_s);
  }
  // A bin wider than the step would give one reading to two grid points; a bin narrower than
  // the stage's resolution would sort readings by the rounding of their positions.
  c.bin_mm = t.number("bin_mm", std::min(c.bin_mm, region.step_mm), {kStageResolutionMm, region.step_mm});
  c.registration_step_mm = t.number("registration_step_mm", c.registration_step_mm, Range{0.5, 200.0});
  // Only a continuous scan registers: a raster scan's region may be larger than a lattice.
  if (strategy == Strategy::kContinuous) {
    if (auto problem = registration_lattice_size_problem(region.size_mm, c.registration_step_mm))
      throw ConfigError(t.key("registration_step_mm"), *problem);
  }
  // At most the deepest indentation (probe.depth_mm <= 5 mm); at least what the stage can
  // place the tip to: a finer tolerance only splits the lines into more segments.
  c.max_depth_error_mm = t.number("max_depth_error_mm", c.max_depth_error_mm, {kStageResolutionMm, 5.0});
  t.finish();
  return c;
}

}  // namespace

core::Matrix3 GeometryConfig::R_BS() const {
  using Eigen::AngleAxisd;
  const double roll = core::deg_to_rad(stage_rpy_deg[0]);
  const double pitch = core::deg_to_rad(stage_rpy_deg[1]);
  const double yaw = core::deg_to_rad(stage_rpy_deg[2]);
  return (AngleAxisd(yaw, core::Vector3::UnitZ()) * AngleAxisd(pitch, core::Vector3::UnitY()) *
          AngleAxisd(roll, core::Vector3::UnitX()))
      .toRotationMatrix();
}

core::Vector3 GeometryConfig::p_BS_B() const {
  return core::mm_to_m(core::Vector3(stage_origin_mm[0], stage_origin_mm[1], stage_origin_mm[2]));
}

int RegionConfig::nx() const { return grid_count(size_mm[0], step_mm); }
int RegionConfig::ny() const { return grid_count(size_mm[1], step_mm); }

const char* to_string(SafetyPolicy policy) { return policy == SafetyPolicy::kAbort ? "abort" : "skip"; }

const char* to_string(TarePolicy policy) {
  switch (policy) {
    case TarePolicy::kEveryPoint: return "every_point";
    case TarePolicy::kEveryRow: return "every_row";
    case TarePolicy::kOnce: return "once";
    case TarePolicy::kNever: return "never";
  }
  return "never";
}

namespace {

CalibrationChoice read_choice(StrictTable& t, const char* name) {
  CalibrationChoice c;
  const toml::node* n = t.node(name);
  if (!n) return c;
  if (const auto text = n->value_exact<std::string>()) {
    if (*text != "latest") {
      throw ConfigError(t.key(name),
                        fmt::format("must be \"latest\" or a calibration id, got \"{}\"", *text));
    }
    c.mode = CalibrationChoice::Mode::kLatest;
  } else if (const auto id = n->value_exact<std::int64_t>()) {
    if (*id < 1) throw ConfigError(t.key(name), fmt::format("a calibration id is at least 1, got {}", *id));
    c.mode = CalibrationChoice::Mode::kId;
    c.id = *id;
  } else {
    throw ConfigError(t.key(name),
                      fmt::format("must be \"latest\" or a calibration id, got {}", config::type_name(*n)));
  }
  return c;
}

// The calibration given in one place: a record choice and explicit values of the same
// calibration would leave the reader guessing which one the scan used.
void refuse_conflict(const toml::table& root, const char* choice_key, const char* table,
                     std::initializer_list<const char*> keys) {
  const toml::table* t = root[table].as_table();
  if (!t) return;
  for (const char* key : keys) {
    if (t->contains(key)) {
      throw ConfigError(choice_key,
                        fmt::format("conflicts with {}.{}: give this calibration either as a record "
                                    "([calibration]) or as values, not both",
                                    table, key));
    }
  }
}

CalibrationConfig read_calibration(StrictTable t, const toml::table& root) {
  CalibrationConfig c;
  if (t.has("rig")) c.rig = plain_text(t, "rig", false);
  if (c.rig.empty()) throw ConfigError(t.key("rig"), "must not be empty");
  c.kinematics = read_choice(t, "kinematics");
  c.loadcells = read_choice(t, "loadcells");
  c.registration = read_choice(t, "registration");
  t.finish();
  if (c.kinematics.selected())
    refuse_conflict(root, "calibration.kinematics", "robot", {"kappa", "theta_c_deg"});
  if (c.loadcells.selected()) {
    refuse_conflict(root, "calibration.loadcells", "loadcells", {"gain_g_per_count", "offset_counts"});
  }
  return c;
}

}  // namespace

Array2 stage_xy_mm(const CalibrationConfig& calibration, double x_mm, double y_mm) {
  if (!calibration.sample_frame) return {x_mm, y_mm};
  const Eigen::Vector2d s =
      core::m_to_mm(calibration.sample_frame->stage_xy_m(core::mm_to_m(Eigen::Vector2d(x_mm, y_mm))));
  return {s.x(), s.y()};
}

Array2 scan_xy_mm(const CalibrationConfig& calibration, double stage_x_mm, double stage_y_mm) {
  if (!calibration.sample_frame) return {stage_x_mm, stage_y_mm};
  const Eigen::Vector2d k = core::m_to_mm(
      calibration.sample_frame->sample_xy_m(core::mm_to_m(Eigen::Vector2d(stage_x_mm, stage_y_mm))));
  return {k.x(), k.y()};
}

void check_region_in_travel(const RegionConfig& region, const StageLimits& stage,
                            const CalibrationConfig& calibration) {
  static constexpr const char* kAxis[] = {"x", "y"};
  const double hi_x = region.origin_mm[0] + (region.nx() - 1) * region.step_mm;
  const double hi_y = region.origin_mm[1] + (region.ny() - 1) * region.step_mm;
  if (!calibration.sample_frame) return;  // read_region checked it
  // Registered: the region is the sample's; its corners must land inside the travel.
  const std::array<Array2, 4> corners = {Array2{region.origin_mm[0], region.origin_mm[1]},
                                         Array2{hi_x, region.origin_mm[1]}, Array2{region.origin_mm[0], hi_y},
                                         Array2{hi_x, hi_y}};
  for (const Array2& c : corners) {
    const Array2 s = stage_xy_mm(calibration, c[0], c[1]);
    for (std::size_t i = 0; i < 2; ++i) {
      if (s[i] < stage.min_mm[i] - 1e-9 || s[i] > stage.max_mm[i] + 1e-9) {
        throw ConfigError(
            "region.size_mm",
            fmt::format(
                "the region's corner at sample ({:g}, {:g}) mm is at stage {} = {:g} mm with registration "
                "{}, outside the stage's travel [{:g}, {:g}] mm",
                c[0], c[1], kAxis[i], s[i], calibration.registration_id.value_or(0), stage.min_mm[i],
                stage.max_mm[i]));
      }
    }
  }
}

const char* to_string(Strategy strategy) {
  switch (strategy) {
    case Strategy::kRaster: return "raster";
    case Strategy::kAdaptive: return "adaptive";
    case Strategy::kContinuous: return "continuous";
  }
  return "raster";
}

ScanConfig parse_scan_config(std::string text, std::string source) {
  ScanConfig cfg;
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(fmt::format("{}:{}:{}", source, where.line, where.column),
                      fmt::format("TOML syntax error: {}", e.description()));
  }
  cfg.text = std::move(text);
  cfg.source = std::move(source);

  StrictTable top(&root, "");
  int simulated = 0;
  cfg.devices = read_devices(StrictTable(top.table("devices"), "devices"), simulated);
  if (const toml::table* sim = top.table("simulator")) {
    cfg.simulator_table = *sim;
    // The whole [simulator] table, [simulator.faults] included, as the simulator reads it.
    cfg.world = devices::sim::simulator_config_from_toml(*sim, "simulator").world;
  } else if (simulated > 0) {
    cfg.world = devices::sim::world_config_from_toml(toml::table{}, "simulator");
  }
  cfg.stage = read_stage(StrictTable(top.table("stage"), "stage"), cfg.world, cfg.devices.simulated,
                         &cfg.devices.stage_reset_on_connect);
  cfg.loadcells = read_loadcells(StrictTable(top.table("loadcells"), "loadcells"), cfg.world);
  cfg.robot = read_robot(StrictTable(top.table("robot"), "robot"));
  cfg.geometry = read_geometry(StrictTable(top.table("geometry"), "geometry"), cfg.world);
  const toml::table* region = top.table("region");
  if (!region) throw ConfigError("region", "required table is missing");
  const toml::node* registration = root["calibration"]["registration"].node();
  cfg.region = read_region(StrictTable(region, "region"), cfg.stage, registration == nullptr);
  cfg.probe = read_probe(StrictTable(top.table("probe"), "probe"), cfg.stage);
  cfg.tare = read_tare(StrictTable(top.table("tare"), "tare"));
  cfg.scan = read_session(StrictTable(top.table("scan"), "scan"));
  cfg.calibration = read_calibration(StrictTable(top.table("calibration"), "calibration"), root);
  if (const toml::table* adaptive = top.table("adaptive")) cfg.adaptive = *adaptive;
  cfg.continuous = read_continuous(StrictTable(top.table("continuous"), "continuous"), cfg.region, cfg.stage,
                                   cfg.scan.strategy);
  top.finish();
  // Checked here so that `plan` and `scan` refuse a bad [adaptive] table before anything runs.
  (void)parse_adaptive_options(cfg.adaptive, cfg.region.step_mm);
  return cfg;
}

ScanConfig load_scan_config(const std::filesystem::path& path) {
  return parse_scan_config(config::read_config_file(path, "configuration file"), path.string());
}

}  // namespace palp::scan

#include "palp/devices/sim/world_config_toml.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "palp/config/config_file.hpp"
#include "palp/config/strict_table.hpp"
#include "palp/config/toml_document.hpp"
#include "palp/core/config_error.hpp"

namespace palp::devices::sim {
namespace {

using config::StrictTable;
using core::ConfigError;

using config::Key;
using config::KeyTable;
using namespace world_keys;

// A seed is any non-negative 64-bit integer.
void read_seed(StrictTable& r, const Key& k, std::uint64_t& out) {
  if (const auto v = r.int64(k)) {
    if (*v < 0) throw ConfigError(r.key(k), fmt::format("must be >= 0, got {}", *v));
    out = static_cast<std::uint64_t>(*v);
  }
}

void read_clock(const toml::table& t, const std::string& p, ClockConfig& c) {
  StrictTable r(&t, kClockTable, p);
  const std::string mode = r.string(kClockMode).value_or(to_string(c.mode));
  try {
    c.mode = parse_clock_mode(mode);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(r.key(kClockMode), e.what());
  }
  c.factor = r.number(kClockFactor).value_or(c.factor);
  r.finish();
}

void read_axes(const toml::table& t, const KeyTable& keys, const std::string& p, AxesConfig& c) {
  StrictTable r(&t, keys, p);
  c.min_mm = r.numbers<3>(kMinMm).value_or(c.min_mm);
  c.max_mm = r.numbers<3>(kMaxMm).value_or(c.max_mm);
  c.max_rate_mm_per_min = r.numbers<3>(kMaxRate).value_or(c.max_rate_mm_per_min);
  c.acceleration_mm_per_s2 = r.numbers<3>(kAccel).value_or(c.acceleration_mm_per_s2);
  c.initial_mm = r.numbers<3>(kInitial).value_or(c.initial_mm);
  c.home_mm = r.numbers<3>(kHome).value_or(c.home_mm);
  c.homing_feed_mm_per_min = r.number(kHomingFeed).value_or(c.homing_feed_mm_per_min);
  c.homing_enabled = r.boolean(kHomingEnabled).value_or(c.homing_enabled);
  c.soft_limits = r.boolean(kSoftLimits).value_or(c.soft_limits);
  c.motion_time_scale = r.number(kTimeScale).value_or(c.motion_time_scale);
  r.finish();
}

void read_phantom(const toml::table& t, const std::string& p, PhantomConfig& c) {
  StrictTable r(&t, kPhantomTable, p);
  c.origin_mm = r.numbers<3>(kOrigin).value_or(c.origin_mm);
  c.size_mm = r.numbers<2>(kSize).value_or(c.size_mm);
  c.thickness_mm = r.number(kThickness).value_or(c.thickness_mm);
  c.tilt_x_deg = r.number(kTiltX).value_or(c.tilt_x_deg);
  c.tilt_y_deg = r.number(kTiltY).value_or(c.tilt_y_deg);
  c.yaw_deg = r.number(kYaw).value_or(c.yaw_deg);
  if (r.has(kSurface)) c.surface = parse_surface_shape(r.choice(kSurface));
  c.surface_radius_mm = r.number(kSurfaceRadius).value_or(c.surface_radius_mm);
  c.youngs_modulus_kpa = r.number(kModulus).value_or(c.youngs_modulus_kpa);
  c.poisson_ratio = r.number(kPoisson).value_or(c.poisson_ratio);
  c.friction_coefficient = r.number(kFriction).value_or(c.friction_coefficient);
  c.friction_velocity_mm_per_s = r.number(kFrictionV).value_or(c.friction_velocity_mm_per_s);
  c.thin_layer_chi_max = r.number(kChiMax).value_or(c.thin_layer_chi_max);
  if (const auto* f = r.table(kModulusField)) {
    StrictTable fr(f, kFieldTable, r.key(kModulusField));
    c.modulus_field.relative_std = fr.number(kRelStd).value_or(c.modulus_field.relative_std);
    c.modulus_field.correlation_mm = fr.number(kCorrelation).value_or(c.modulus_field.correlation_mm);
    c.modulus_field.modes = fr.integer(kModes).value_or(c.modulus_field.modes);
    read_seed(fr, kFieldSeed, c.modulus_field.seed);
    fr.finish();
  }
  if (const auto* n = r.node(kInclusions)) {
    const auto* arr = n->as_array();
    if (!arr) {
      throw ConfigError(r.key(kInclusions), StrictTable::wrong_type("an array of tables ([[...inclusions]])",
                                                                    config::type_name(*n)));
    }
    c.inclusions.clear();
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string k = fmt::format("{}[{}]", r.key(kInclusions), i);
      const auto* bt = arr->get(i)->as_table();
      if (!bt) {
        throw ConfigError(k, StrictTable::wrong_type("a table with x_mm, y_mm, diameter_mm, depth_mm",
                                                     config::type_name(*arr->get(i))));
      }
      StrictTable br(bt, kBallTable, k);
      InclusionConfig b;
      b.x_mm = br.required_number(kBallX);
      b.y_mm = br.required_number(kBallY);
      b.diameter_mm = br.required_number(kBallD);
      b.depth_mm = br.required_number(kBallDepth);
      br.finish();
      c.inclusions.push_back(b);
    }
  }
  r.finish();
}

void read_robot(const toml::table& t, const std::string& p, RobotConfig& c) {
  StrictTable r(&t, kRobotTable, p);
  c.length_mm = r.number(kLength).value_or(c.length_mm);
  c.pitch_radius_mm = r.number(kPitch).value_or(c.pitch_radius_mm);
  c.youngs_modulus_gpa = r.number(kE).value_or(c.youngs_modulus_gpa);
  c.backbone_outer_diameter_mm = r.number(kOd).value_or(c.backbone_outer_diameter_mm);
  c.backbone_inner_diameter_mm = r.number(kId).value_or(c.backbone_inner_diameter_mm);
  c.kappa = r.number(kKappa).value_or(c.kappa);
  c.theta_c_deg = r.number(kThetaC).value_or(c.theta_c_deg);
  c.tip_radius_mm = r.number(kTip).value_or(c.tip_radius_mm);
  if (const auto* m = r.table(kMount)) {
    StrictTable mr(m, kMountTable, r.key(kMount));
    c.mount.rpy_deg = mr.numbers<3>(kRpy).value_or(c.mount.rpy_deg);
    c.mount.translation_mm = mr.numbers<3>(kTranslation).value_or(c.mount.translation_mm);
    mr.finish();
  }
  r.finish();
}

void read_load_cells(const toml::table& t, const std::string& p, LoadCellConfig& c) {
  StrictTable r(&t, kLoadCellTable, p);
  c.rate_hz = r.number(kRate).value_or(c.rate_hz);
  c.latency_ms = r.number(kLatency).value_or(c.latency_ms);
  c.adc_bits = r.integer(kAdcBits).value_or(c.adc_bits);
  c.gain_g_per_count = r.numbers<3>(kGain).value_or(c.gain_g_per_count);
  c.offset_counts = r.numbers<3>(kOffset).value_or(c.offset_counts);
  c.pretension_g = r.number(kPretension).value_or(c.pretension_g);
  r.finish();
}

void read_noise(const toml::table& t, const std::string& p, NoiseConfig& c) {
  StrictTable r(&t, kNoiseTable, p);
  c.load_cell_g = r.number(kNoiseG).value_or(c.load_cell_g);
  c.drift_g = r.number(kDrift).value_or(c.drift_g);
  c.drift_period_s = r.number(kDriftPeriod).value_or(c.drift_period_s);
  read_seed(r, kNoiseSeed, c.seed);
  r.finish();
}

}  // namespace

WorldConfig world_config_from_toml(const toml::table& table, const std::string& prefix, bool faults_allowed) {
  WorldConfig c;
  StrictTable r(&table, kWorldTable, prefix);
  read_seed(r, kSeed, c.seed);
  // Sub-seeds default to the master seed unless given explicitly.
  c.phantom.modulus_field.seed = c.seed;
  c.noise.seed = c.seed + 1;
  if (const auto* t = r.table(kClock)) read_clock(*t, r.key(kClock), c.clock);
  if (const auto* t = r.table(kStage)) read_axes(*t, kStageTable, r.key(kStage), c.stage);
  if (const auto* t = r.table(kActuators)) read_axes(*t, kActuatorsTable, r.key(kActuators), c.actuators);
  if (const auto* t = r.table(kPhantom)) read_phantom(*t, r.key(kPhantom), c.phantom);
  if (const auto* t = r.table(kRobot)) read_robot(*t, r.key(kRobot), c.robot);
  if (const auto* t = r.table(kLoadCells)) read_load_cells(*t, r.key(kLoadCells), c.load_cells);
  if (const auto* t = r.table(kNoise)) read_noise(*t, r.key(kNoise), c.noise);
  if (!faults_allowed && r.has(kFaults)) throw ConfigError(r.key(kFaults), "unknown key");
  (void)r.table(kFaults);  // type-checked here, read by simulator_config_from_toml
  r.finish();
  c.validate(prefix);
  return c;
}

WorldConfig world_config_from_toml(const toml::table& table, const std::string& prefix) {
  return world_config_from_toml(table, prefix, false);
}

const toml::table* simulator_table_of(const config::Document& document) {
  const toml::node* node = config::toml_root(document).get("simulator");
  if (!node) return nullptr;
  const auto* t = node->as_table();
  if (!t) throw ConfigError("simulator", StrictTable::wrong_type("a table", config::type_name(*node)));
  return t;
}

WorldConfig world_config_from_file(const std::string& path) {
  const config::Document document = config::parse_toml(config::read_config_file(path, "world file"), path);
  if (const toml::table* t = simulator_table_of(document)) return world_config_from_toml(*t, "simulator");
  WorldConfig c;
  c.validate();
  return c;
}

std::vector<const config::KeyTable*> world_key_tables() {
  return {&kWorldTable, &kClockTable, &kStageTable, &kActuatorsTable, &kPhantomTable, &kFieldTable,
          &kBallTable,  &kRobotTable, &kMountTable, &kLoadCellTable,  &kNoiseTable};
}

}  // namespace palp::devices::sim

#include "palp/mapping/rig/rig_config.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "palp/config/strict_table.hpp"
#include "palp/config/toml_document.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/motion_limits.hpp"
#include "palp/devices/sim/fault_injection.hpp"
#include "palp/devices/sim/world_config_toml.hpp"
#include "palp/devices/uri.hpp"
#include "palp/mapping/rig/simulator_setup.hpp"

#include "device_mix.hpp"

namespace palp::rig {
namespace {

using config::Key;
using config::StrictTable;
using core::ConfigError;
using namespace keys;

// ---- the readers ---------------------------------------------------------------------------

DevicesConfig read_devices(StrictTable t) {
  DevicesConfig d;
  const std::pair<const Key*, std::string*> uris[] = {
      {&kStageUri, &d.stage}, {&kActuatorsUri, &d.actuators}, {&kLoadCellsUri, &d.loadcells}};
  detail::DeviceMix mix;
  for (auto [key, uri] : uris) {
    *uri = t.string_value(*key);
    try {
      mix.add(devices::parse_device_uri(*uri));
    } catch (const ConfigError& e) {
      throw ConfigError(t.key(*key), e.what());
    }
  }
  d.named = t.present();
  t.finish();
  if (mix.mixed()) {
    throw ConfigError(t.key(*uris[mix.first_real()].first),
                      "cannot mix real devices with the in-process simulator: name all three "
                      "devices, or none");
  }
  d.simulated = mix.all_simulated();
  return d;
}

StageLimits read_stage(StrictTable t, const devices::sim::WorldConfig* world, bool stage_simulated,
                       bool* reset_on_connect) {
  *reset_on_connect = t.boolean(kResetOnConnect).value_or(kResetOnConnect.fallback_bool());
  if (stage_simulated) {
    // The simulated stage's travel and rates are the world's: one place to set them.
    for (const Key* limit : {&kMinMm, &kMaxMm, &kMaxRate, &kAccel}) {
      if (t.has(*limit)) {
        throw ConfigError(t.key(*limit),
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
    s.min_mm = t.numbers<3>(kMinMm).value_or(s.min_mm);
    s.max_mm = t.numbers<3>(kMaxMm).value_or(s.max_mm);
  } else {
    s.min_mm = t.required_numbers<3>(kMinMm);
    s.max_mm = t.required_numbers<3>(kMaxMm);
  }
  s.max_rate_mm_per_min = t.numbers<3>(kMaxRate).value_or(s.max_rate_mm_per_min);
  s.acceleration_mm_per_s2 = t.numbers<3>(kAccel).value_or(s.acceleration_mm_per_s2);
  t.finish();
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(s.max_mm[i] > s.min_mm[i])) {
      throw ConfigError(
          fmt::format("{}[{}]", t.key(kMaxMm), i),
          fmt::format("must be above stage.min_mm[{}] ({:g}), got {:g}", i, s.min_mm[i], s.max_mm[i]));
    }
  }
  return s;
}

LoadCellCalibration read_loadcells(StrictTable t, const devices::sim::WorldConfig* world) {
  LoadCellCalibration c;
  if (world) {
    c.rate_hz = world->load_cells.rate_hz;
    c.latency_ms = world->load_cells.latency_ms;
    c.gain_g_per_count = world->load_cells.gain_g_per_count;
    c.offset_counts = world->load_cells.offset_counts;
  }
  c.rate_hz = t.number(kRateHz).value_or(c.rate_hz);
  c.latency_ms = t.number(kLatencyMs).value_or(c.latency_ms);
  if (world) {
    c.gain_g_per_count = t.numbers<3>(kGain).value_or(c.gain_g_per_count);
    c.offset_counts = t.numbers<3>(kOffset).value_or(c.offset_counts);
  } else {
    c.gain_g_per_count = t.required_numbers<3>(kGain);
    c.offset_counts = t.required_numbers<3>(kOffset);
  }
  t.finish();
  for (std::size_t i = 0; i < 3; ++i) {
    if (c.gain_g_per_count[i] == 0.0) {
      throw ConfigError(fmt::format("{}[{}]", t.key(kGain), i), "must not be zero, got 0");
    }
  }
  return c;
}

std::optional<core::Configuration> read_configuration(StrictTable& t, const core::RobotParameters& p) {
  const toml::node* n = t.node(kConfiguration);
  if (!n) return std::nullopt;
  if (const auto text = n->value_exact<std::string>()) {
    if (*text != "auto") {
      throw ConfigError(
          t.key(kConfiguration),
          fmt::format("must be \"auto\" or a table with theta_deg and delta_deg, got \"{}\"", *text));
    }
    return std::nullopt;
  }
  const toml::table* ct = n->as_table();
  if (!ct) {
    throw ConfigError(t.key(kConfiguration),
                      StrictTable::wrong_type("\"auto\" or a table", config::type_name(*n)));
  }
  StrictTable c(ct, kConfigurationTable, t.key(kConfiguration));
  const double theta_deg = c.required_number(kThetaDeg);
  const double delta_deg = c.required_number(kDeltaDeg);
  c.finish();
  if (std::abs(theta_deg - 90.0) < 2.0) {
    throw ConfigError(c.key(kThetaDeg),
                      fmt::format("{:g} is within 2 deg of the straight configuration (90), where only one "
                                  "force direction is sensible",
                                  theta_deg));
  }
  const core::Configuration psi{core::deg_to_rad(theta_deg), core::deg_to_rad(delta_deg)};
  try {
    core::validate_configuration(p, psi);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(c.key(kThetaDeg), e.what());
  }
  return psi;
}

RobotSetup read_robot(StrictTable t) {
  RobotSetup r;
  core::RobotParameters& p = r.parameters;
  // Absent keys keep RobotParameters' defaults (the list's, checked by test_rig_config).
  const auto mm = [&](const Key& k, double& field_m) {
    if (const auto v = t.number(k)) field_m = core::mm_to_m(*v);
  };
  const auto deg = [&](const Key& k, double& field_rad) {
    if (const auto v = t.number(k)) field_rad = core::deg_to_rad(*v);
  };
  const auto gpa = [&](const Key& k, double& field_pa) {
    if (const auto v = t.number(k)) field_pa = core::gpa_to_pa(*v);
  };
  mm(kLength, p.length_m);
  mm(kPitch, p.pitch_radius_m);
  deg(kDivision, p.division_angle_rad);
  gpa(kEp, p.youngs_modulus_primary_pa);
  gpa(kEs, p.youngs_modulus_secondary_pa);
  mm(kDop, p.outer_diameter_primary_m);
  mm(kDip, p.inner_diameter_primary_m);
  mm(kDos, p.outer_diameter_secondary_m);
  mm(kDis, p.inner_diameter_secondary_m);
  p.kappa = t.number(kKappa).value_or(p.kappa);
  deg(kThetaC, p.theta_c_rad);
  deg(kThetaLMin, p.theta_L_min_rad);
  r.tip_radius_m = core::mm_to_m(t.value(kTipRadius));
  if (p.inner_diameter_primary_m >= p.outer_diameter_primary_m) {
    throw ConfigError(
        t.key(kDip),
        fmt::format("must be below robot.outer_diameter_primary_mm ({:g}), got {:g}",
                    core::m_to_mm(p.outer_diameter_primary_m), core::m_to_mm(p.inner_diameter_primary_m)));
  }
  if (p.inner_diameter_secondary_m >= p.outer_diameter_secondary_m) {
    throw ConfigError(t.key(kDis),
                      fmt::format("must be below robot.outer_diameter_secondary_mm ({:g}), got {:g}",
                                  core::m_to_mm(p.outer_diameter_secondary_m),
                                  core::m_to_mm(p.inner_diameter_secondary_m)));
  }
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(t.prefix(), e.what());
  }
  r.configuration = read_configuration(t, p);
  t.finish();
  return r;
}

GeometryConfig read_geometry(StrictTable t, const devices::sim::WorldConfig* world) {
  GeometryConfig g;
  if (world) {
    g.stage_rpy_deg = t.numbers<3>(kStageRpy).value_or(world->robot.mount.rpy_deg);
    g.stage_origin_mm = t.numbers<3>(kStageOrigin).value_or(world->robot.mount.translation_mm);
  } else {
    g.stage_rpy_deg = t.required_numbers<3>(kStageRpy);
    g.stage_origin_mm = t.required_numbers<3>(kStageOrigin);
  }
  if (const auto n = t.numbers<3>(kContactNormal)) {
    const core::Vector3 v((*n)[0], (*n)[1], (*n)[2]);
    if (!(v.norm() > 1e-9))
      throw ConfigError(t.key(kContactNormal), "must not be the zero vector, got [0, 0, 0]");
    g.contact_normal_B = v.normalized();
  } else {
    // The sample's top face looks along +Z_S (stage +Z presses it into the tip).
    g.contact_normal_B = g.R_BS() * core::Vector3::UnitZ();
  }
  t.finish();
  return g;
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

bool is_simulator_uri(const std::string& uri) {
  try {
    return devices::parse_device_uri(uri).scheme == devices::DeviceUri::Scheme::kSim;
  } catch (const ConfigError&) {
    return false;
  }
}

RigConfig read_rig_config(const config::Document& document) {
  RigConfig cfg;
  StrictTable top(&config::toml_root(document), kRootTable);
  cfg.devices = read_devices(StrictTable(top.table(kDevicesTableKey), kDevicesTable));
  // [simulator], read once: the world and its faults.
  if (const toml::table* sim = top.table(kSimulatorTableKey)) {
    auto setup = std::make_shared<SimulatorSetup>();
    setup->config = devices::sim::simulator_config_from_toml(*sim, "simulator");
    setup->from_table = true;
    cfg.simulator = std::move(setup);
  } else if (cfg.devices.simulated) {
    auto setup = std::make_shared<SimulatorSetup>();
    setup->config.world = devices::sim::world_config_from_toml(toml::table{}, "simulator");
    cfg.simulator = std::move(setup);
  }
  const devices::sim::WorldConfig* world = simulated_world(cfg);
  cfg.stage = read_stage(StrictTable(top.table(kStageTableKey), kStageTable), world, cfg.devices.simulated,
                         &cfg.devices.stage_reset_on_connect);
  cfg.loadcells = read_loadcells(StrictTable(top.table(kLoadCellsTableKey), kLoadCellTable), world);
  cfg.robot = read_robot(StrictTable(top.table(kRobotTableKey), kRobotTable));
  cfg.geometry = read_geometry(StrictTable(top.table(kGeometryTableKey), kGeometryTable), world);
  return cfg;
}

std::span<const config::Key> rig_table_keys() { return kRootKeys; }

std::vector<const config::KeyTable*> rig_key_tables() {
  std::vector<const config::KeyTable*> tables = {&kDevicesTable, &kStageTable,         &kLoadCellTable,
                                                 &kRobotTable,   &kConfigurationTable, &kGeometryTable};
  for (const config::KeyTable* t : devices::sim::world_key_tables()) tables.push_back(t);
  for (const config::KeyTable* t : devices::sim::fault_key_tables()) tables.push_back(t);
  return tables;
}

const devices::sim::WorldConfig* simulated_world(const RigConfig& config) {
  return config.simulator ? &config.simulator->config.world : nullptr;
}

devices::sim::SimulatorConfig simulator_config(const RigConfig& config) {
  return config.simulator ? config.simulator->config : devices::sim::SimulatorConfig{};
}

}  // namespace palp::rig

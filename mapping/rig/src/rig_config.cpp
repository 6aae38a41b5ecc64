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
using config::KeyTable;
using config::Range;
using config::StrictTable;
using config::Type;
using core::ConfigError;

constexpr Range kPosition{-devices::kGrblMaxPositionMm, devices::kGrblMaxPositionMm};
constexpr Range kFeed{devices::kGrblMinFeedMmPerMin, devices::kGrblMaxFeedMmPerMin};
constexpr Range kAcceleration{devices::kGrblMinAccelerationMmPerS2, devices::kGrblMaxAccelerationMmPerS2};

// ---- the key lists -------------------------------------------------------------------------

constexpr Key kDevicesTableKey{
    .name = "devices", .type = Type::kTable, .doc = "which devices: the in-process simulator or real ones"};
constexpr Key kStageTableKey{
    .name = "stage", .type = Type::kTable, .doc = "the XYZ stage's travel and rates"};
constexpr Key kLoadCellsTableKey{
    .name = "loadcells", .type = Type::kTable, .doc = "the load cells' calibration"};
constexpr Key kRobotTableKey{
    .name = "robot", .type = Type::kTable, .doc = "the robot's model (the one the sensor believes)"};
constexpr Key kGeometryTableKey{
    .name = "geometry", .type = Type::kTable, .doc = "where the stage sits in the robot's base frame"};
constexpr Key kSimulatorTableKey{.name = "simulator",
                                 .type = Type::kTable,
                                 .doc = "the simulated world (phantom, true robot, stage, noise, faults)"};
constexpr Key kRootKeys[] = {kDevicesTableKey, kStageTableKey,    kLoadCellsTableKey,
                             kRobotTableKey,   kGeometryTableKey, kSimulatorTableKey};
constexpr KeyTable kRootTable{"", "the rig's tables", kRootKeys};

constexpr Key kStageUri{.name = "stage",
                        .type = Type::kString,
                        .unit = "URI",
                        .default_text = "\"sim\"",
                        .doc = "XYZ stage: serial:///dev/ttyUSB0?baud=115200, tcp://host:port or sim",
                        .range_note = "all three sim, or none"};
constexpr Key kActuatorsUri{.name = "actuators",
                            .type = Type::kString,
                            .unit = "URI",
                            .default_text = "\"sim\"",
                            .doc = "the robot's actuation unit (GRBL, X/Y/Z = backbones 1-3)"};
constexpr Key kLoadCellsUri{.name = "loadcells",
                            .type = Type::kString,
                            .unit = "URI",
                            .default_text = "\"sim\"",
                            .doc = "the three-channel load-cell board"};
constexpr Key kDevicesKeys[] = {kStageUri, kActuatorsUri, kLoadCellsUri};
constexpr KeyTable kDevicesTable{
    "devices", "the devices, by URI (a file without [devices] runs on the simulator)", kDevicesKeys};

constexpr Key kResetOnConnect{
    .name = "reset_on_connect",
    .type = Type::kBoolean,
    .default_text = "false",
    .doc =
        "soft-reset the stage (0x18) when the scan connects (aborts whatever it runs); "
        "allowed with a sim stage"};
constexpr Key kMinMm{.name = "min_mm",
                     .type = Type::kNumbers,
                     .unit = "mm",
                     .range = kPosition,
                     .default_text = "world's / (required)",
                     .doc = "travel of X, Y, Z (MPos)",
                     .range_note = "not with a sim stage (set simulator.stage)",
                     .size = 3};
constexpr Key kMaxMm{.name = "max_mm",
                     .type = Type::kNumbers,
                     .unit = "mm",
                     .range = kPosition,
                     .default_text = "world's / (required)",
                     .doc = "travel of X, Y, Z (MPos)",
                     .range_note = "> min_mm; not with a sim stage",
                     .size = 3};
constexpr Key kMaxRate{.name = "max_rate_mm_per_min",
                       .type = Type::kNumbers,
                       .unit = "mm/min",
                       .range = kFeed,
                       .default_text = "world's / [500, 500, 500]",
                       .doc = "GRBL $110-$112",
                       .range_note = "not with a sim stage",
                       .size = 3};
constexpr Key kAccel{.name = "acceleration_mm_per_s2",
                     .type = Type::kNumbers,
                     .unit = "mm/s^2",
                     .range = kAcceleration,
                     .default_text = "world's / [10, 10, 10]",
                     .doc = "GRBL $120-$122",
                     .range_note = "not with a sim stage",
                     .size = 3};
constexpr Key kStageKeys[] = {kResetOnConnect, kMinMm, kMaxMm, kMaxRate, kAccel};
constexpr KeyTable kStageTable{
    "stage", "the XYZ stage (\"world's / X\": the simulated world's when there is one, else X)", kStageKeys};

constexpr Key kRateHz{.name = "rate_hz",
                      .unit = "Hz",
                      .range = {devices::kLoadCellMinRateHz, devices::kLoadCellMaxRateHz},
                      .default_text = "world's / 80",
                      .doc = "readings per second"};
constexpr Key kLatencyMs{.name = "latency_ms",
                         .unit = "ms",
                         .range = {0.0, 1000.0},
                         .default_text = "world's / 20",
                         .doc = "how long after the force a reading arrives (HX711 at 80 Hz: about 20)"};
constexpr Key kGain{.name = "gain_g_per_count",
                    .type = Type::kNumbers,
                    .unit = "g/count",
                    .default_text = "world's / (required)",
                    .doc = "grams = (counts - offset) * gain",
                    .range_note = "!= 0; not with calibration.loadcells",
                    .size = 3};
constexpr Key kOffset{.name = "offset_counts",
                      .type = Type::kNumbers,
                      .unit = "count",
                      .default_text = "world's / (required)",
                      .doc = "the counts at no force",
                      .range_note = "not with calibration.loadcells",
                      .size = 3};
constexpr Key kLoadCellKeys[] = {kRateHz, kLatencyMs, kGain, kOffset};
constexpr KeyTable kLoadCellTable{"loadcells", "the load-cell board's rate and calibration", kLoadCellKeys};

// Physical ranges of the robot's build, wide enough for any continuum robot of this kind
// (the paper's: L = 50 mm, r = 3 mm, NiTi tubes of 0.889 / 0.762 mm, E = 62 GPa), so that a
// typing error (a length of 1e300 mm, a modulus in Pa instead of GPa) is refused with its key.
// Up to 1 m of backbone: a longer one of such tubes buckles under its own actuation forces;
// the backbones' circle within 0.1 mm to 100 mm; tube diameters up to 20 mm; Young's moduli up
// to 1200 GPa, diamond's; the calibration gain of Eqs. (32)-(33) near 1 (the paper's rig: 1.169).
constexpr Range kTubeDiameterMm{0.0, 20.0, true, false};
constexpr Range kYoungsModulusGpa{0.0, 1200.0, true, false};
constexpr Key kLength{.name = "length_mm",
                      .unit = "mm",
                      .range = {1.0, 1000.0},
                      .fallback = 50.0,
                      .default_text = "50",
                      .doc = "L, primary backbone (Table II)"};
constexpr Key kPitch{.name = "pitch_radius_mm",
                     .unit = "mm",
                     .range = {0.1, 100.0},
                     .fallback = 3.0,
                     .default_text = "3",
                     .doc = "r"};
constexpr Key kDivision{.name = "division_angle_deg",
                        .unit = "deg",
                        .range = {0.0, 180.0, true, true},
                        .fallback = 120.0,
                        .default_text = "120",
                        .doc = "beta"};
constexpr Key kEp{.name = "youngs_modulus_primary_gpa",
                  .unit = "GPa",
                  .range = kYoungsModulusGpa,
                  .fallback = 62.0,
                  .default_text = "62",
                  .doc = "E_p"};
constexpr Key kEs{.name = "youngs_modulus_secondary_gpa",
                  .unit = "GPa",
                  .range = kYoungsModulusGpa,
                  .fallback = 62.0,
                  .default_text = "62",
                  .doc = "E_s"};
constexpr Key kDop{.name = "outer_diameter_primary_mm",
                   .unit = "mm",
                   .range = kTubeDiameterMm,
                   .fallback = 0.889,
                   .default_text = "0.889",
                   .doc = "d_op"};
constexpr Key kDip{.name = "inner_diameter_primary_mm",
                   .unit = "mm",
                   .range = kTubeDiameterMm,
                   .fallback = 0.762,
                   .default_text = "0.762",
                   .doc = "d_ip",
                   .range_note = "< outer_diameter_primary_mm"};
constexpr Key kDos{.name = "outer_diameter_secondary_mm",
                   .unit = "mm",
                   .range = kTubeDiameterMm,
                   .fallback = 0.889,
                   .default_text = "0.889",
                   .doc = "d_os"};
constexpr Key kDis{.name = "inner_diameter_secondary_mm",
                   .unit = "mm",
                   .range = kTubeDiameterMm,
                   .fallback = 0.762,
                   .default_text = "0.762",
                   .doc = "d_is",
                   .range_note = "< outer_diameter_secondary_mm"};
constexpr Key kKappa{.name = "kappa",
                     .range = {0.5, 2.0},
                     .fallback = 1.0,
                     .default_text = "1",
                     .doc = "calibration, Eqs. (32)-(33) (paper's rig: 1.169)",
                     .range_note = "not with calibration.kinematics"};
constexpr Key kThetaC{.name = "theta_c_deg",
                      .unit = "deg",
                      .range = {-90.0, 90.0},
                      .fallback = 0.0,
                      .default_text = "0",
                      .doc = "calibration theta_c (paper's rig: 15.21)",
                      .range_note = "not with calibration.kinematics"};
constexpr Key kThetaLMin{.name = "theta_l_min_deg",
                         .unit = "deg",
                         .range = {0.0, 90.0, false, true},
                         .fallback = 0.0,
                         .default_text = "0",
                         .doc = "most bent theta_L accepted"};
constexpr Key kConfiguration{
    .name = "configuration",
    .type = Type::kVariant,
    .default_text = "\"auto\"",
    .doc = "\"auto\" (best sensing for the contact normal) or a table [robot.configuration]",
    .range_note = "\"auto\" or a table"};
constexpr Key kRobotKeys[] = {kLength, kPitch, kDivision, kEp,     kEs,        kDop,          kDip,
                              kDos,    kDis,   kKappa,    kThetaC, kThetaLMin, kConfiguration};
constexpr KeyTable kRobotTable{"robot", "the robot's model (Table II), the one the force sensing believes",
                               kRobotKeys};

constexpr Key kThetaDeg{.name = "theta_deg",
                        .unit = "deg",
                        .range = {0.0, 180.0},
                        .default_text = "(required)",
                        .doc = "theta_L held while probing",
                        .range_note = ">= theta_l_min_deg, not within 2 deg of 90 (straight: rank 1)"};
constexpr Key kDeltaDeg{.name = "delta_deg",
                        .unit = "deg",
                        .range = {-360.0, 360.0},
                        .default_text = "(required)",
                        .doc = "delta"};
constexpr Key kConfigurationKeys[] = {kThetaDeg, kDeltaDeg};
constexpr KeyTable kConfigurationTable{"robot.configuration", "a fixed configuration psi held while probing",
                                       kConfigurationKeys};

constexpr Key kStageRpy{.name = "stage_rpy_deg",
                        .type = Type::kNumbers,
                        .unit = "deg",
                        .range = {-360.0, 360.0},
                        .default_text = "world's mount / (required)",
                        .doc = "R_BS = Rz(yaw) Ry(pitch) Rx(roll): stage frame S in base frame B",
                        .size = 3};
constexpr Key kStageOrigin{.name = "stage_origin_mm",
                           .type = Type::kNumbers,
                           .unit = "mm",
                           .range = kPosition,
                           .default_text = "world's mount / (required)",
                           .doc = "p_BS_B: origin of S in B",
                           .size = 3};
constexpr Key kContactNormal{.name = "contact_normal",
                             .type = Type::kNumbers,
                             .default_text = "R_BS [0, 0, 1]",
                             .doc = "unit contact normal in B (force of the tissue on the tip)",
                             .range_note = "normalised, not zero",
                             .size = 3};
constexpr Key kGeometryKeys[] = {kStageRpy, kStageOrigin, kContactNormal};
constexpr KeyTable kGeometryTable{"geometry", "the stage frame S in the robot's base frame B", kGeometryKeys};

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
  *reset_on_connect = t.boolean(kResetOnConnect).value_or(false);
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

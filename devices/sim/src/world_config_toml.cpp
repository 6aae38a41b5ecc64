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

// The world's key lists ([simulator] and its subtables). Their ranges are documented here
// and checked by WorldConfig::validate once the whole world is read (a travel's bounds
// depend on each other), except adc_bits and modulus_field.modes, checked as they are read.
using config::Key;
using config::KeyTable;
using config::Range;
using config::Type;

constexpr double kInf = 1e300;
constexpr Range kPos{-1e5, 1e5};
constexpr Range kRateRange{1.0, 100000.0};

constexpr std::string_view kClockModes[] = {"realtime", "scaled", "instant"};

constexpr Key kSeed{.name = "seed",
                    .type = Type::kInteger,
                    .default_text = "1",
                    .doc = "master seed (modulus field, noise) unless overridden below",
                    .range_note = ">= 0"};
constexpr Key kClock{.name = "clock", .type = Type::kTable, .doc = "the simulated clock ([simulator.clock])"};
constexpr Key kStage{
    .name = "stage", .type = Type::kTable, .doc = "the XYZ stage's GRBL ([simulator.stage])"};
constexpr Key kActuators{.name = "actuators",
                         .type = Type::kTable,
                         .doc = "the robot's actuation GRBL, X/Y/Z = q1/q2/q3 ([simulator.actuators])"};
constexpr Key kPhantom{
    .name = "phantom", .type = Type::kTable, .doc = "the silicone sample ([simulator.phantom])"};
constexpr Key kRobot{.name = "robot",
                     .type = Type::kTable,
                     .doc = "the TRUE robot (may differ from [robot], the model the sensor believes)"};
constexpr Key kLoadCells{
    .name = "load_cells", .type = Type::kTable, .doc = "the load-cell board ([simulator.load_cells])"};
constexpr Key kNoise{
    .name = "noise", .type = Type::kTable, .doc = "load-cell noise and drift ([simulator.noise])"};
constexpr Key kFaults{
    .name = "faults",
    .type = Type::kTable,
    .doc = "fault injection ([simulator.faults]); not in a `palpate sim` world read as a world only"};
constexpr Key kWorldKeys[] = {kSeed,  kClock,     kStage, kActuators, kPhantom,
                              kRobot, kLoadCells, kNoise, kFaults};

constexpr Key kClockMode{.name = "mode",
                         .type = Type::kChoice,
                         .default_text = "\"instant\"",
                         .doc = "realtime, scaled (by factor) or instant (no waiting)",
                         .choices = kClockModes};
constexpr Key kClockFactor{.name = "factor",
                           .range = {0.001, 1e6},
                           .fallback = 1.0,
                           .default_text = "1",
                           .doc = "simulated s per wall s (scaled mode)",
                           .range_checked_on_read = false};
constexpr Key kClockKeys[] = {kClockMode, kClockFactor};

constexpr Key kMinMm{.name = "min_mm",
                     .type = Type::kNumbers,
                     .unit = "mm",
                     .range = kPos,
                     .default_text = "stage [0, 0, 0]; actuators [-6, -6, -6]",
                     .doc = "travel lower limits X, Y, Z (MPos)",
                     .size = 3,
                     .range_checked_on_read = false};
constexpr Key kMaxMm{.name = "max_mm",
                     .type = Type::kNumbers,
                     .unit = "mm",
                     .range = kPos,
                     .default_text = "stage [100, 50, 40]; actuators [6, 6, 6]",
                     .doc = "travel upper limits",
                     .range_note = "> min_mm",
                     .size = 3,
                     .range_checked_on_read = false};
constexpr Key kMaxRate{.name = "max_rate_mm_per_min",
                       .type = Type::kNumbers,
                       .unit = "mm/min",
                       .range = kRateRange,
                       .default_text = "stage [3000, 3000, 1200]; actuators [600]*3",
                       .doc = "max rate per axis ($110-$112)",
                       .size = 3,
                       .range_checked_on_read = false};
constexpr Key kAccel{.name = "acceleration_mm_per_s2",
                     .type = Type::kNumbers,
                     .unit = "mm/s^2",
                     .range = kRateRange,
                     .default_text = "stage [200, 200, 100]; actuators [100]*3",
                     .doc = "acceleration per axis ($120-$122)",
                     .size = 3,
                     .range_checked_on_read = false};
constexpr Key kInitial{.name = "initial_mm",
                       .type = Type::kNumbers,
                       .unit = "mm",
                       .default_text = "stage [50, 25, 0]; actuators [0]*3",
                       .doc = "position at power-up",
                       .range_note = "inside the travel",
                       .size = 3,
                       .range_checked_on_read = false};
constexpr Key kHome{.name = "home_mm",
                    .type = Type::kNumbers,
                    .unit = "mm",
                    .default_text = "[0, 0, 0]",
                    .doc = "position reached by homing",
                    .range_note = "inside the travel",
                    .size = 3,
                    .range_checked_on_read = false};
constexpr Key kHomingFeed{.name = "homing_feed_mm_per_min",
                          .unit = "mm/min",
                          .range = kRateRange,
                          .default_text = "stage 1000; actuators 300",
                          .doc = "homing speed",
                          .range_checked_on_read = false};
constexpr Key kHomingEnabled{.name = "homing_enabled",
                             .type = Type::kBoolean,
                             .default_text = "false",
                             .doc = "$22: boot locked in alarm until $H/$X"};
constexpr Key kSoftLimits{.name = "soft_limits",
                          .type = Type::kBoolean,
                          .default_text = "true",
                          .doc = "$20: a target outside the travel raises ALARM:2"};
constexpr Key kTimeScale{
    .name = "motion_time_scale",
    .range = {1.0, 100.0},
    .default_text = "1",
    .doc = "motion takes this many times longer than the rates and accelerations say (dwells are not scaled)",
    .range_checked_on_read = false};
constexpr Key kAxesKeys[] = {kMinMm, kMaxMm,      kMaxRate,       kAccel,      kInitial,
                             kHome,  kHomingFeed, kHomingEnabled, kSoftLimits, kTimeScale};

constexpr Key kOrigin{.name = "origin_mm",
                      .type = Type::kNumbers,
                      .unit = "mm",
                      .default_text = "[0, 0, 0]",
                      .doc = "sample corner (frame K origin) on the carriage, in S at MPos 0",
                      .size = 3};
constexpr Key kSize{.name = "size_mm",
                    .type = Type::kNumbers,
                    .unit = "mm",
                    .range = Range::positive(),
                    .default_text = "[90, 35]",
                    .doc = "block size along K's x and y",
                    .size = 2,
                    .range_checked_on_read = false};
constexpr Key kThickness{.name = "thickness_mm",
                         .unit = "mm",
                         .range = Range::positive(),
                         .default_text = "15",
                         .doc = "block thickness at its centre",
                         .range_checked_on_read = false};
constexpr Key kTiltX{.name = "tilt_x_deg",
                     .unit = "deg",
                     .range = {-30.0, 30.0, true, true},
                     .default_text = "0",
                     .doc = "surface rises along +x by tan(tilt_x)",
                     .range_checked_on_read = false};
constexpr Key kTiltY{.name = "tilt_y_deg",
                     .unit = "deg",
                     .range = {-30.0, 30.0, true, true},
                     .default_text = "0",
                     .doc = "surface rises along +y by tan(tilt_y)",
                     .range_checked_on_read = false};
constexpr Key kModulus{.name = "youngs_modulus_kpa",
                       .unit = "kPa",
                       .range = Range::positive(),
                       .default_text = "90",
                       .doc = "silicone E (Ecoflex 00-50 ~ 90)",
                       .range_checked_on_read = false};
constexpr Key kPoisson{.name = "poisson_ratio",
                       .range = {0.0, 0.5},
                       .default_text = "0.5",
                       .doc = "nu",
                       .range_checked_on_read = false};
constexpr Key kFriction{.name = "friction_coefficient",
                        .range = Range::non_negative(),
                        .default_text = "0.3",
                        .doc = "Coulomb mu",
                        .range_checked_on_read = false};
constexpr Key kFrictionV{.name = "friction_velocity_mm_per_s",
                         .unit = "mm/s",
                         .range = {1e-6, kInf},
                         .default_text = "0.01",
                         .doc = "regularisation of sign(v): mu F_n v / sqrt(v^2 + v0^2)",
                         .range_checked_on_read = false};
constexpr Key kChiMax{
    .name = "thin_layer_chi_max",
    .range = Range::positive(),
    .default_text = "1.2",
    .doc = "smooth saturation of chi = sqrt(R d) / h (the Dimitriadis fit is valid to about 1)",
    .range_checked_on_read = false};
constexpr Key kModulusField{.name = "modulus_field",
                            .type = Type::kTable,
                            .doc = "the random texture of E ([simulator.phantom.modulus_field])"};
constexpr Key kInclusions{.name = "inclusions",
                          .type = Type::kTables,
                          .doc = "hard balls in the block ([[simulator.phantom.inclusions]])"};
constexpr Key kPhantomKeys[] = {kOrigin,  kSize,     kThickness, kTiltX,  kTiltY,        kModulus,
                                kPoisson, kFriction, kFrictionV, kChiMax, kModulusField, kInclusions};

constexpr Key kRelStd{.name = "relative_std",
                      .range = {0.0, 0.3},
                      .default_text = "0.03",
                      .doc = "std of E / E0 - 1",
                      .range_checked_on_read = false};
constexpr Key kCorrelation{.name = "correlation_mm",
                           .unit = "mm",
                           .range = {0.01, kInf},
                           .default_text = "3",
                           .doc = "Gaussian correlation length",
                           .range_checked_on_read = false};
constexpr Key kModes{.name = "modes",
                     .type = Type::kInteger,
                     .range = {1.0, 4096.0},
                     .fallback = 64.0,
                     .default_text = "64",
                     .doc = "random Fourier modes"};
constexpr Key kFieldSeed{
    .name = "seed", .type = Type::kInteger, .default_text = "simulator.seed", .doc = "the texture's seed"};
constexpr Key kFieldKeys[] = {kRelStd, kCorrelation, kModes, kFieldSeed};

constexpr Key kBallX{.name = "x_mm",
                     .unit = "mm",
                     .default_text = "(required)",
                     .doc = "ball centre in K",
                     .range_note = "inside the block",
                     .range_checked_on_read = false};
constexpr Key kBallY{.name = "y_mm",
                     .unit = "mm",
                     .default_text = "(required)",
                     .doc = "ball centre in K",
                     .range_note = "inside the block",
                     .range_checked_on_read = false};
constexpr Key kBallD{.name = "diameter_mm",
                     .unit = "mm",
                     .range = Range::positive(),
                     .default_text = "(required)",
                     .doc = "ball diameter",
                     .range_checked_on_read = false};
constexpr Key kBallDepth{.name = "depth_mm",
                         .unit = "mm",
                         .range = Range::non_negative(),
                         .default_text = "(required)",
                         .doc = "top of the ball below the surface",
                         .range_note = "the ball inside the block",
                         .range_checked_on_read = false};
constexpr Key kBallKeys[] = {kBallX, kBallY, kBallD, kBallDepth};

constexpr Key kLength{.name = "length_mm",
                      .unit = "mm",
                      .default_text = "50",
                      .doc = "L (Table II)",
                      .range_checked_on_read = false};
constexpr Key kPitch{
    .name = "pitch_radius_mm", .unit = "mm", .default_text = "3", .doc = "r", .range_checked_on_read = false};
constexpr Key kE{.name = "youngs_modulus_gpa",
                 .unit = "GPa",
                 .default_text = "62",
                 .doc = "E of all backbones",
                 .range_checked_on_read = false};
constexpr Key kOd{.name = "backbone_outer_diameter_mm",
                  .unit = "mm",
                  .default_text = "0.889",
                  .doc = "all backbones",
                  .range_checked_on_read = false};
constexpr Key kId{.name = "backbone_inner_diameter_mm",
                  .unit = "mm",
                  .default_text = "0.762",
                  .doc = "all backbones",
                  .range_checked_on_read = false};
constexpr Key kKappa{.name = "kappa",
                     .default_text = "1",
                     .doc = "calibration (32)-(34) of the true robot",
                     .range_checked_on_read = false};
constexpr Key kThetaC{.name = "theta_c_deg",
                      .unit = "deg",
                      .default_text = "0",
                      .doc = "calibration theta_c of the true robot",
                      .range_checked_on_read = false};
constexpr Key kTip{.name = "tip_radius_mm",
                   .unit = "mm",
                   .range = Range::positive(),
                   .default_text = "1.5",
                   .doc = "rigid sphere centred at the tip point T",
                   .range_checked_on_read = false};
constexpr Key kMount{.name = "mount",
                     .type = Type::kTable,
                     .doc = "the stage frame S in the base frame B ([simulator.robot.mount])"};
constexpr Key kRobotKeys[] = {kLength, kPitch, kE, kOd, kId, kKappa, kThetaC, kTip, kMount};

constexpr Key kRpy{.name = "rpy_deg",
                   .type = Type::kNumbers,
                   .unit = "deg",
                   .default_text = "[0, -90, 0]",
                   .doc = "R_BS = Rz(yaw) Ry(pitch) Rx(roll)",
                   .size = 3};
constexpr Key kTranslation{.name = "translation_mm",
                           .type = Type::kNumbers,
                           .unit = "mm",
                           .default_text = "[52.8, -40, -47.3]",
                           .doc = "p_BS_B: origin of S in B",
                           .size = 3};
constexpr Key kMountKeys[] = {kRpy, kTranslation};

constexpr Key kRate{.name = "rate_hz",
                    .unit = "Hz",
                    .range = {1.0, 1000.0},
                    .default_text = "80",
                    .doc = "readings per second",
                    .range_checked_on_read = false};
constexpr Key kLatency{.name = "latency_ms",
                       .unit = "ms",
                       .range = {0.0, 1000.0},
                       .default_text = "20",
                       .doc = "a reading leaves the board this long after the force it shows",
                       .range_checked_on_read = false};
constexpr Key kAdcBits{.name = "adc_bits",
                       .type = Type::kInteger,
                       .unit = "bit",
                       .range = {8.0, 24.0},
                       .fallback = 12.0,
                       .default_text = "12",
                       .doc = "signed counts in [-2^(b-1), 2^(b-1) - 1]"};
constexpr Key kGain{.name = "gain_g_per_count",
                    .type = Type::kNumbers,
                    .unit = "g/count",
                    .default_text = "[1, 1, 1]",
                    .doc = "counts = tau_g / gain + offset",
                    .range_note = "!= 0",
                    .size = 3};
constexpr Key kOffset{.name = "offset_counts",
                      .type = Type::kNumbers,
                      .unit = "count",
                      .default_text = "[0, 0, 0]",
                      .doc = "the counts at no force",
                      .size = 3};
constexpr Key kPretension{.name = "pretension_g",
                          .unit = "g",
                          .default_text = "200",
                          .doc = "common-mode pretension on the three backbones"};
constexpr Key kLoadCellKeys[] = {kRate, kLatency, kAdcBits, kGain, kOffset, kPretension};

constexpr Key kNoiseG{.name = "load_cell_g",
                      .unit = "g",
                      .range = Range::non_negative(),
                      .default_text = "10",
                      .doc = "uniform noise half-width per reading (paper: +-10 g)",
                      .range_checked_on_read = false};
constexpr Key kDrift{.name = "drift_g",
                     .unit = "g",
                     .range = Range::non_negative(),
                     .default_text = "2",
                     .doc = "slow drift amplitude per channel",
                     .range_checked_on_read = false};
constexpr Key kDriftPeriod{.name = "drift_period_s",
                           .unit = "s",
                           .range = {1.0, kInf},
                           .default_text = "600",
                           .doc = "drift period",
                           .range_checked_on_read = false};
constexpr Key kNoiseSeed{
    .name = "seed", .type = Type::kInteger, .default_text = "simulator.seed + 1", .doc = "the noise's seed"};
constexpr Key kNoiseKeys[] = {kNoiseG, kDrift, kDriftPeriod, kNoiseSeed};

constexpr KeyTable kWorldTable{
    "simulator", "the simulated world: true robot, stage, phantom, load cells, clock; every key optional",
    kWorldKeys};
constexpr KeyTable kClockTable{"simulator.clock", "how simulated time passes", kClockKeys};
constexpr KeyTable kStageTable{
    "simulator.stage", "the simulated XYZ stage's GRBL (the same keys for [simulator.actuators])", kAxesKeys};
constexpr KeyTable kActuatorsTable{"simulator.actuators", "the simulated actuation unit's GRBL", kAxesKeys};
constexpr KeyTable kPhantomTable{"simulator.phantom", "the silicone block on the stage's carriage",
                                 kPhantomKeys};
constexpr KeyTable kFieldTable{"simulator.phantom.modulus_field",
                               "the random texture of the phantom's modulus", kFieldKeys};
constexpr KeyTable kBallTable{"simulator.phantom.inclusions",
                              "one hard ball ([[simulator.phantom.inclusions]])", kBallKeys};
constexpr KeyTable kRobotTable{"simulator.robot", "the true robot", kRobotKeys};
constexpr KeyTable kMountTable{"simulator.robot.mount", "where the stage sits in the robot's base frame",
                               kMountKeys};
constexpr KeyTable kLoadCellTable{"simulator.load_cells", "the simulated load-cell board", kLoadCellKeys};
constexpr KeyTable kNoiseTable{"simulator.noise", "the load cells' noise and drift", kNoiseKeys};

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

#pragma once
// The key lists of the simulated world ([simulator] and its subtables; [simulator.faults]'s
// are fault_injection.cpp's): name, type, unit, range, default, doc. Each scalar default (and
// each array of equal numbers) is written here once: the structs of world_config.hpp
// initialise their members from these keys. Their ranges are documented here and checked by
// WorldConfig::validate once the whole world is read (a travel's bounds depend on each other),
// except adc_bits and modulus_field.modes, checked as they are read. No toml++ here.

#include <string_view>

#include "palp/config/key_list.hpp"

namespace palp::devices::sim::world_keys {

using config::Key;
using config::KeyTable;
using config::Range;
using config::Type;

inline constexpr double kInf = 1e300;
inline constexpr Range kPos{-1e5, 1e5};
inline constexpr Range kRateRange{1.0, 100000.0};

inline constexpr std::string_view kClockModes[] = {"realtime", "scaled", "instant"};

inline constexpr Key kSeed{.name = "seed",
                           .type = Type::kInteger,
                           .fallback = 1.0,
                           .doc = "master seed (modulus field, noise) unless overridden below",
                           .range_note = ">= 0"};
inline constexpr Key kClock{
    .name = "clock", .type = Type::kTable, .doc = "the simulated clock ([simulator.clock])"};
inline constexpr Key kStage{
    .name = "stage", .type = Type::kTable, .doc = "the XYZ stage's GRBL ([simulator.stage])"};
inline constexpr Key kActuators{
    .name = "actuators",
    .type = Type::kTable,
    .doc = "the robot's actuation GRBL, X/Y/Z = q1/q2/q3 ([simulator.actuators])"};
inline constexpr Key kPhantom{
    .name = "phantom", .type = Type::kTable, .doc = "the silicone sample ([simulator.phantom])"};
inline constexpr Key kRobot{.name = "robot",
                            .type = Type::kTable,
                            .doc = "the TRUE robot (may differ from [robot], the model the sensor believes)"};
inline constexpr Key kLoadCells{
    .name = "load_cells", .type = Type::kTable, .doc = "the load-cell board ([simulator.load_cells])"};
inline constexpr Key kNoise{
    .name = "noise", .type = Type::kTable, .doc = "load-cell noise and drift ([simulator.noise])"};
inline constexpr Key kFaults{
    .name = "faults",
    .type = Type::kTable,
    .doc = "fault injection ([simulator.faults]); not in a `palpate sim` world read as a world only"};
inline constexpr Key kWorldKeys[] = {kSeed,  kClock,     kStage, kActuators, kPhantom,
                                     kRobot, kLoadCells, kNoise, kFaults};

inline constexpr Key kClockMode{.name = "mode",
                                .type = Type::kChoice,
                                .default_text = "\"instant\"",
                                .doc = "realtime, scaled (by factor) or instant (no waiting)",
                                .choices = kClockModes};
inline constexpr Key kClockFactor{.name = "factor",
                                  .range = {0.001, 1e6},
                                  .fallback = 1.0,

                                  .doc = "simulated s per wall s (scaled mode)",
                                  .range_checked_on_read = false};
inline constexpr Key kClockKeys[] = {kClockMode, kClockFactor};

inline constexpr Key kMinMm{.name = "min_mm",
                            .type = Type::kNumbers,
                            .unit = "mm",
                            .range = kPos,
                            .default_text = "stage [0, 0, 0]; actuators [-6, -6, -6]",
                            .doc = "travel lower limits X, Y, Z (MPos)",
                            .size = 3,
                            .range_checked_on_read = false};
inline constexpr Key kMaxMm{.name = "max_mm",
                            .type = Type::kNumbers,
                            .unit = "mm",
                            .range = kPos,
                            .default_text = "stage [100, 50, 40]; actuators [6, 6, 6]",
                            .doc = "travel upper limits",
                            .range_note = "> min_mm",
                            .size = 3,
                            .range_checked_on_read = false};
inline constexpr Key kMaxRate{.name = "max_rate_mm_per_min",
                              .type = Type::kNumbers,
                              .unit = "mm/min",
                              .range = kRateRange,
                              .default_text = "stage [3000, 3000, 1200]; actuators [600]*3",
                              .doc = "max rate per axis ($110-$112)",
                              .size = 3,
                              .range_checked_on_read = false};
inline constexpr Key kAccel{.name = "acceleration_mm_per_s2",
                            .type = Type::kNumbers,
                            .unit = "mm/s^2",
                            .range = kRateRange,
                            .default_text = "stage [200, 200, 100]; actuators [100]*3",
                            .doc = "acceleration per axis ($120-$122)",
                            .size = 3,
                            .range_checked_on_read = false};
inline constexpr Key kInitial{.name = "initial_mm",
                              .type = Type::kNumbers,
                              .unit = "mm",
                              .default_text = "stage [50, 25, 0]; actuators [0]*3",
                              .doc = "position at power-up",
                              .range_note = "inside the travel",
                              .size = 3,
                              .range_checked_on_read = false};
inline constexpr Key kHome{.name = "home_mm",
                           .type = Type::kNumbers,
                           .unit = "mm",
                           .fallback = 0.0,
                           .doc = "position reached by homing",
                           .range_note = "inside the travel",
                           .size = 3,
                           .range_checked_on_read = false};
inline constexpr Key kHomingFeed{.name = "homing_feed_mm_per_min",
                                 .unit = "mm/min",
                                 .range = kRateRange,
                                 .default_text = "stage 1000; actuators 300",
                                 .doc = "homing speed",
                                 .range_checked_on_read = false};
inline constexpr Key kHomingEnabled{.name = "homing_enabled",
                                    .type = Type::kBoolean,
                                    .fallback = 0.0,
                                    .doc = "$22: boot locked in alarm until $H/$X"};
inline constexpr Key kSoftLimits{.name = "soft_limits",
                                 .type = Type::kBoolean,
                                 .fallback = 1.0,
                                 .doc = "$20: a target outside the travel raises ALARM:2"};
inline constexpr Key kTimeScale{
    .name = "motion_time_scale",
    .range = {1.0, 100.0},
    .fallback = 1.0,
    .doc = "motion takes this many times longer than the rates and accelerations say (dwells are not scaled)",
    .range_checked_on_read = false};
inline constexpr Key kAxesKeys[] = {kMinMm, kMaxMm,      kMaxRate,       kAccel,      kInitial,
                                    kHome,  kHomingFeed, kHomingEnabled, kSoftLimits, kTimeScale};

inline constexpr Key kOrigin{.name = "origin_mm",
                             .type = Type::kNumbers,
                             .unit = "mm",
                             .fallback = 0.0,
                             .doc = "sample corner (frame K origin) on the carriage, in S at MPos 0",
                             .size = 3};
inline constexpr Key kSize{.name = "size_mm",
                           .type = Type::kNumbers,
                           .unit = "mm",
                           .range = Range::positive(),
                           .default_text = "[90, 35]",
                           .doc = "block size along K's x and y",
                           .size = 2,
                           .range_checked_on_read = false};
inline constexpr Key kThickness{.name = "thickness_mm",
                                .unit = "mm",
                                .range = Range::positive(),
                                .fallback = 15.0,
                                .doc = "block thickness at its centre (the top's height there)",
                                .range_checked_on_read = false};
inline constexpr Key kTiltX{.name = "tilt_x_deg",
                            .unit = "deg",
                            .range = {-30.0, 30.0, true, true},
                            .fallback = 0.0,
                            .doc = "surface rises along +x by tan(tilt_x)",
                            .range_checked_on_read = false};
inline constexpr Key kTiltY{.name = "tilt_y_deg",
                            .unit = "deg",
                            .range = {-30.0, 30.0, true, true},
                            .fallback = 0.0,
                            .doc = "surface rises along +y by tan(tilt_y)",
                            .range_checked_on_read = false};
inline constexpr Key kYaw{.name = "yaw_deg",
                          .unit = "deg",
                          .range = {-360.0, 360.0},
                          .fallback = 0.0,
                          .doc =
                              "the sample turned on the carriage about its corner (K's origin), "
                              "counter-clockwise seen from above: K's x is S's x turned by yaw",
                          .range_checked_on_read = false};
inline constexpr std::string_view kSurfaceShapes[] = {"plane", "cylinder", "dome"};
inline constexpr Key kSurface{.name = "surface",
                              .type = Type::kChoice,
                              .default_text = "\"plane\"",
                              .doc =
                                  "the top's shape: a plane, a cylinder (its axis along K's y) or a dome "
                                  "(a sphere cap), the curved ones highest over the block's centre",
                              .choices = kSurfaceShapes};
inline constexpr Key kSurfaceRadius{
    .name = "surface_radius_mm",
    .unit = "mm",
    .range = Range::positive(),
    .fallback = 60.0,
    .doc =
        "the cylinder's or the dome's radius (unused for a plane); the top falls by R - sqrt(R^2 - r^2) "
        "at r from the centre (r along K's x for a cylinder), on top of the tilt",
    .range_note =
        "> the farthest footprint point from the centre (along x for a cylinder); the top above "
        "the bottom everywhere",
    .range_checked_on_read = false};
inline constexpr Key kModulus{.name = "youngs_modulus_kpa",
                              .unit = "kPa",
                              .range = Range::positive(),
                              .fallback = 90.0,
                              .doc = "silicone E (Ecoflex 00-50 ~ 90)",
                              .range_checked_on_read = false};
inline constexpr Key kPoisson{.name = "poisson_ratio",
                              .range = {0.0, 0.5},
                              .fallback = 0.5,
                              .doc = "nu",
                              .range_checked_on_read = false};
inline constexpr Key kFriction{.name = "friction_coefficient",
                               .range = Range::non_negative(),
                               .fallback = 0.3,
                               .doc = "Coulomb mu",
                               .range_checked_on_read = false};
inline constexpr Key kFrictionV{.name = "friction_velocity_mm_per_s",
                                .unit = "mm/s",
                                .range = {1e-6, kInf},
                                .fallback = 0.01,
                                .doc = "regularisation of sign(v): mu F_n v / sqrt(v^2 + v0^2)",
                                .range_checked_on_read = false};
inline constexpr Key kChiMax{
    .name = "thin_layer_chi_max",
    .range = Range::positive(),
    .fallback = 1.2,
    .doc = "smooth saturation of chi = sqrt(R d) / h (the Dimitriadis fit is valid to about 1)",
    .range_checked_on_read = false};
inline constexpr Key kModulusField{.name = "modulus_field",
                                   .type = Type::kTable,
                                   .doc = "the random texture of E ([simulator.phantom.modulus_field])"};
inline constexpr Key kInclusions{.name = "inclusions",
                                 .type = Type::kTables,
                                 .doc = "hard balls in the block ([[simulator.phantom.inclusions]])"};
inline constexpr Key kPhantomKeys[] = {kOrigin,   kSize,      kThickness,     kTiltX,        kTiltY,
                                       kYaw,      kSurface,   kSurfaceRadius, kModulus,      kPoisson,
                                       kFriction, kFrictionV, kChiMax,        kModulusField, kInclusions};

inline constexpr Key kRelStd{.name = "relative_std",
                             .range = {0.0, 0.3},
                             .fallback = 0.03,
                             .doc = "std of E / E0 - 1",
                             .range_checked_on_read = false};
inline constexpr Key kCorrelation{.name = "correlation_mm",
                                  .unit = "mm",
                                  .range = {0.01, kInf},
                                  .fallback = 3.0,
                                  .doc = "Gaussian correlation length",
                                  .range_checked_on_read = false};
inline constexpr Key kModes{.name = "modes",
                            .type = Type::kInteger,
                            .range = {1.0, 4096.0},
                            .fallback = 64.0,

                            .doc = "random Fourier modes"};
inline constexpr Key kFieldSeed{
    .name = "seed", .type = Type::kInteger, .default_text = "simulator.seed", .doc = "the texture's seed"};
inline constexpr Key kFieldKeys[] = {kRelStd, kCorrelation, kModes, kFieldSeed};

inline constexpr Key kBallX{.name = "x_mm",
                            .unit = "mm",
                            .default_text = "(required)",
                            .doc = "ball centre in K",
                            .range_note = "inside the block",
                            .range_checked_on_read = false};
inline constexpr Key kBallY{.name = "y_mm",
                            .unit = "mm",
                            .default_text = "(required)",
                            .doc = "ball centre in K",
                            .range_note = "inside the block",
                            .range_checked_on_read = false};
inline constexpr Key kBallD{.name = "diameter_mm",
                            .unit = "mm",
                            .range = Range::positive(),
                            .default_text = "(required)",
                            .doc = "ball diameter",
                            .range_checked_on_read = false};
inline constexpr Key kBallDepth{.name = "depth_mm",
                                .unit = "mm",
                                .range = Range::non_negative(),
                                .default_text = "(required)",
                                .doc = "top of the ball below the surface",
                                .range_note = "the ball inside the block",
                                .range_checked_on_read = false};
inline constexpr Key kBallKeys[] = {kBallX, kBallY, kBallD, kBallDepth};

inline constexpr Key kLength{.name = "length_mm",
                             .unit = "mm",
                             .fallback = 50.0,
                             .doc = "L (Table II)",
                             .range_checked_on_read = false};
inline constexpr Key kPitch{
    .name = "pitch_radius_mm", .unit = "mm", .fallback = 3.0, .doc = "r", .range_checked_on_read = false};
inline constexpr Key kE{.name = "youngs_modulus_gpa",
                        .unit = "GPa",
                        .fallback = 62.0,
                        .doc = "E of all backbones",
                        .range_checked_on_read = false};
inline constexpr Key kOd{.name = "backbone_outer_diameter_mm",
                         .unit = "mm",
                         .fallback = 0.889,
                         .doc = "all backbones",
                         .range_checked_on_read = false};
inline constexpr Key kId{.name = "backbone_inner_diameter_mm",
                         .unit = "mm",
                         .fallback = 0.762,
                         .doc = "all backbones",
                         .range_checked_on_read = false};
inline constexpr Key kKappa{.name = "kappa",
                            .fallback = 1.0,
                            .doc = "calibration (32)-(34) of the true robot",
                            .range_checked_on_read = false};
inline constexpr Key kThetaC{.name = "theta_c_deg",
                             .unit = "deg",
                             .fallback = 0.0,
                             .doc = "calibration theta_c of the true robot",
                             .range_checked_on_read = false};
inline constexpr Key kTip{.name = "tip_radius_mm",
                          .unit = "mm",
                          .range = Range::positive(),
                          .fallback = 1.5,
                          .doc = "rigid sphere centred at the tip point T",
                          .range_checked_on_read = false};
inline constexpr Key kMount{.name = "mount",
                            .type = Type::kTable,
                            .doc = "the stage frame S in the base frame B ([simulator.robot.mount])"};
inline constexpr Key kRobotKeys[] = {kLength, kPitch, kE, kOd, kId, kKappa, kThetaC, kTip, kMount};

inline constexpr Key kRpy{.name = "rpy_deg",
                          .type = Type::kNumbers,
                          .unit = "deg",
                          .default_text = "[0, -90, 0]",
                          .doc = "R_BS = Rz(yaw) Ry(pitch) Rx(roll)",
                          .size = 3};
inline constexpr Key kTranslation{.name = "translation_mm",
                                  .type = Type::kNumbers,
                                  .unit = "mm",
                                  .default_text = "[52.8, -40, -47.3]",
                                  .doc = "p_BS_B: origin of S in B",
                                  .size = 3};
inline constexpr Key kMountKeys[] = {kRpy, kTranslation};

inline constexpr Key kRate{.name = "rate_hz",
                           .unit = "Hz",
                           .range = {1.0, 1000.0},
                           .fallback = 80.0,
                           .doc = "readings per second",
                           .range_checked_on_read = false};
inline constexpr Key kLatency{.name = "latency_ms",
                              .unit = "ms",
                              .range = {0.0, 1000.0},
                              .fallback = 20.0,
                              .doc = "a reading leaves the board this long after the force it shows",
                              .range_checked_on_read = false};
inline constexpr Key kAdcBits{.name = "adc_bits",
                              .type = Type::kInteger,
                              .unit = "bit",
                              .range = {8.0, 24.0},
                              .fallback = 12.0,

                              .doc = "signed counts in [-2^(b-1), 2^(b-1) - 1]"};
inline constexpr Key kGain{.name = "gain_g_per_count",
                           .type = Type::kNumbers,
                           .unit = "g/count",
                           .fallback = 1.0,
                           .doc = "counts = tau_g / gain + offset",
                           .range_note = "!= 0",
                           .size = 3};
inline constexpr Key kOffset{.name = "offset_counts",
                             .type = Type::kNumbers,
                             .unit = "count",
                             .fallback = 0.0,
                             .doc = "the counts at no force",
                             .size = 3};
inline constexpr Key kPretension{.name = "pretension_g",
                                 .unit = "g",
                                 .fallback = 200.0,
                                 .doc = "common-mode pretension on the three backbones"};
inline constexpr Key kLoadCellKeys[] = {kRate, kLatency, kAdcBits, kGain, kOffset, kPretension};

inline constexpr Key kNoiseG{.name = "load_cell_g",
                             .unit = "g",
                             .range = Range::non_negative(),
                             .fallback = 10.0,
                             .doc = "uniform noise half-width per reading (paper: +-10 g)",
                             .range_checked_on_read = false};
inline constexpr Key kDrift{.name = "drift_g",
                            .unit = "g",
                            .range = Range::non_negative(),
                            .fallback = 2.0,
                            .doc = "slow drift amplitude per channel",
                            .range_checked_on_read = false};
inline constexpr Key kDriftPeriod{.name = "drift_period_s",
                                  .unit = "s",
                                  .range = {1.0, kInf},
                                  .fallback = 600.0,
                                  .doc = "drift period",
                                  .range_checked_on_read = false};
inline constexpr Key kNoiseSeed{
    .name = "seed", .type = Type::kInteger, .default_text = "simulator.seed + 1", .doc = "the noise's seed"};
inline constexpr Key kNoiseKeys[] = {kNoiseG, kDrift, kDriftPeriod, kNoiseSeed};

inline constexpr KeyTable kWorldTable{
    "simulator", "the simulated world: true robot, stage, phantom, load cells, clock; every key optional",
    kWorldKeys};
inline constexpr KeyTable kClockTable{"simulator.clock", "how simulated time passes", kClockKeys};
inline constexpr KeyTable kStageTable{
    "simulator.stage", "the simulated XYZ stage's GRBL (the same keys for [simulator.actuators])", kAxesKeys};
inline constexpr KeyTable kActuatorsTable{"simulator.actuators", "the simulated actuation unit's GRBL",
                                          kAxesKeys};
inline constexpr KeyTable kPhantomTable{"simulator.phantom", "the silicone block on the stage's carriage",
                                        kPhantomKeys};
inline constexpr KeyTable kFieldTable{"simulator.phantom.modulus_field",
                                      "the random texture of the phantom's modulus", kFieldKeys};
inline constexpr KeyTable kBallTable{"simulator.phantom.inclusions",
                                     "one hard ball ([[simulator.phantom.inclusions]])", kBallKeys};
inline constexpr KeyTable kRobotTable{"simulator.robot", "the true robot", kRobotKeys};
inline constexpr KeyTable kMountTable{"simulator.robot.mount",
                                      "where the stage sits in the robot's base frame", kMountKeys};
inline constexpr KeyTable kLoadCellTable{"simulator.load_cells", "the simulated load-cell board",
                                         kLoadCellKeys};
inline constexpr KeyTable kNoiseTable{"simulator.noise", "the load cells' noise and drift", kNoiseKeys};

}  // namespace palp::devices::sim::world_keys

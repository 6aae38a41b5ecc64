#pragma once
// The key lists of the rig's tables ([devices], [stage], [loadcells], [robot],
// [robot.configuration], [geometry]; [simulator]'s are the simulator's): name, type, unit,
// range, default, doc. Each default is written once: here, and the structs of rig_config.hpp
// initialise their members from these keys, except [robot]'s, which are the model's
// (core::RobotParameters) and which these keys show. No toml++ here.

#include "palp/config/key_list.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/devices/motion_limits.hpp"

namespace palp::rig::keys {

using config::Key;
using config::KeyTable;
using config::Range;
using config::Type;

inline constexpr Range kPosition{-devices::kGrblMaxPositionMm, devices::kGrblMaxPositionMm};
inline constexpr Range kFeed{devices::kGrblMinFeedMmPerMin, devices::kGrblMaxFeedMmPerMin};
inline constexpr Range kAcceleration{devices::kGrblMinAccelerationMmPerS2,
                                     devices::kGrblMaxAccelerationMmPerS2};

inline constexpr Key kDevicesTableKey{
    .name = "devices", .type = Type::kTable, .doc = "which devices: the in-process simulator or real ones"};
inline constexpr Key kStageTableKey{
    .name = "stage", .type = Type::kTable, .doc = "the XYZ stage's travel and rates"};
inline constexpr Key kLoadCellsTableKey{
    .name = "loadcells", .type = Type::kTable, .doc = "the load cells' calibration"};
inline constexpr Key kRobotTableKey{
    .name = "robot", .type = Type::kTable, .doc = "the robot's model (the one the sensor believes)"};
inline constexpr Key kGeometryTableKey{
    .name = "geometry", .type = Type::kTable, .doc = "where the stage sits in the robot's base frame"};
inline constexpr Key kSimulatorTableKey{
    .name = "simulator",
    .type = Type::kTable,
    .doc = "the simulated world (phantom, true robot, stage, noise, faults)"};
inline constexpr Key kRootKeys[] = {kDevicesTableKey, kStageTableKey,    kLoadCellsTableKey,
                                    kRobotTableKey,   kGeometryTableKey, kSimulatorTableKey};
inline constexpr KeyTable kRootTable{"", "the rig's tables", kRootKeys};

inline constexpr Key kStageUri{.name = "stage",
                               .type = Type::kString,
                               .unit = "URI",
                               .default_text = "\"sim\"",
                               .doc = "XYZ stage: serial:///dev/ttyUSB0?baud=115200, tcp://host:port or sim",
                               .range_note = "all three sim, or none"};
inline constexpr Key kActuatorsUri{.name = "actuators",
                                   .type = Type::kString,
                                   .unit = "URI",
                                   .default_text = "\"sim\"",
                                   .doc = "the robot's actuation unit (GRBL, X/Y/Z = backbones 1-3)"};
inline constexpr Key kLoadCellsUri{.name = "loadcells",
                                   .type = Type::kString,
                                   .unit = "URI",
                                   .default_text = "\"sim\"",
                                   .doc = "the three-channel load-cell board"};
inline constexpr Key kDevicesKeys[] = {kStageUri, kActuatorsUri, kLoadCellsUri};
inline constexpr KeyTable kDevicesTable{
    "devices", "the devices, by URI (a file without [devices] runs on the simulator)", kDevicesKeys};

inline constexpr Key kResetOnConnect{
    .name = "reset_on_connect",
    .type = Type::kBoolean,
    .fallback = 0.0,
    .doc =
        "soft-reset the stage (0x18) when the scan connects (aborts whatever it runs); "
        "allowed with a sim stage"};
inline constexpr Key kMinMm{.name = "min_mm",
                            .type = Type::kNumbers,
                            .unit = "mm",
                            .range = kPosition,
                            .default_text = "world's / (required)",
                            .doc = "travel of X, Y, Z (MPos)",
                            .range_note = "not with a sim stage (set simulator.stage)",
                            .size = 3};
inline constexpr Key kMaxMm{.name = "max_mm",
                            .type = Type::kNumbers,
                            .unit = "mm",
                            .range = kPosition,
                            .default_text = "world's / (required)",
                            .doc = "travel of X, Y, Z (MPos)",
                            .range_note = "> min_mm; not with a sim stage",
                            .size = 3};
inline constexpr Key kMaxRate{.name = "max_rate_mm_per_min",
                              .type = Type::kNumbers,
                              .unit = "mm/min",
                              .range = kFeed,
                              .fallback = 500.0,
                              .default_text = "world's / {}",
                              .doc = "GRBL $110-$112",
                              .range_note = "not with a sim stage",
                              .size = 3};
inline constexpr Key kAccel{.name = "acceleration_mm_per_s2",
                            .type = Type::kNumbers,
                            .unit = "mm/s^2",
                            .range = kAcceleration,
                            .fallback = 10.0,
                            .default_text = "world's / {}",
                            .doc = "GRBL $120-$122",
                            .range_note = "not with a sim stage",
                            .size = 3};
inline constexpr Key kStageKeys[] = {kResetOnConnect, kMinMm, kMaxMm, kMaxRate, kAccel};
inline constexpr KeyTable kStageTable{
    "stage", "the XYZ stage (\"world's / X\": the simulated world's when there is one, else X)", kStageKeys};

inline constexpr Key kRateHz{.name = "rate_hz",
                             .unit = "Hz",
                             .range = {devices::kLoadCellMinRateHz, devices::kLoadCellMaxRateHz},
                             .fallback = 80.0,
                             .default_text = "world's / {}",
                             .doc = "readings per second"};
inline constexpr Key kLatencyMs{
    .name = "latency_ms",
    .unit = "ms",
    .range = {0.0, 1000.0},
    .fallback = 20.0,
    .default_text = "world's / {}",
    .doc = "how long after the force a reading arrives (HX711 at 80 Hz: about 20)"};
inline constexpr Key kGain{.name = "gain_g_per_count",
                           .type = Type::kNumbers,
                           .unit = "g/count",
                           .default_text = "world's / (required)",
                           .doc = "grams = (counts - offset) * gain",
                           .range_note = "!= 0; not with calibration.loadcells",
                           .size = 3};
inline constexpr Key kOffset{.name = "offset_counts",
                             .type = Type::kNumbers,
                             .unit = "count",
                             .default_text = "world's / (required)",
                             .doc = "the counts at no force",
                             .range_note = "not with calibration.loadcells",
                             .size = 3};
inline constexpr Key kLoadCellKeys[] = {kRateHz, kLatencyMs, kGain, kOffset};
inline constexpr KeyTable kLoadCellTable{"loadcells", "the load-cell board's rate and calibration",
                                         kLoadCellKeys};

// Physical ranges of the robot's build, wide enough for any continuum robot of this kind
// (the paper's: L = 50 mm, r = 3 mm, NiTi tubes of 0.889 / 0.762 mm, E = 62 GPa), so that a
// typing error (a length of 1e300 mm, a modulus in Pa instead of GPa) is refused with its key.
// Up to 1 m of backbone: a longer one of such tubes buckles under its own actuation forces;
// the backbones' circle within 0.1 mm to 100 mm; tube diameters up to 20 mm; Young's moduli up
// to 1200 GPa, diamond's; the calibration gain of Eqs. (32)-(33) near 1 (the paper's rig: 1.169).
// The defaults are the model's own (core::RobotParameters, which cannot see a key list), in
// the file's units.
inline constexpr core::RobotParameters kModel{};
inline constexpr Range kTubeDiameterMm{0.0, 20.0, true, false};
inline constexpr Range kYoungsModulusGpa{0.0, 1200.0, true, false};
inline constexpr Key kLength{.name = "length_mm",
                             .unit = "mm",
                             .range = {1.0, 1000.0},
                             .fallback = core::m_to_mm(kModel.length_m),
                             .doc = "L, primary backbone (Table II)"};
inline constexpr Key kPitch{.name = "pitch_radius_mm",
                            .unit = "mm",
                            .range = {0.1, 100.0},
                            .fallback = core::m_to_mm(kModel.pitch_radius_m),
                            .doc = "r"};
inline constexpr Key kDivision{.name = "division_angle_deg",
                               .unit = "deg",
                               .range = {0.0, 180.0, true, true},
                               .fallback = core::rad_to_deg(kModel.division_angle_rad),
                               .doc = "beta"};
inline constexpr Key kEp{.name = "youngs_modulus_primary_gpa",
                         .unit = "GPa",
                         .range = kYoungsModulusGpa,
                         .fallback = core::pa_to_gpa(kModel.youngs_modulus_primary_pa),
                         .doc = "E_p"};
inline constexpr Key kEs{.name = "youngs_modulus_secondary_gpa",
                         .unit = "GPa",
                         .range = kYoungsModulusGpa,
                         .fallback = core::pa_to_gpa(kModel.youngs_modulus_secondary_pa),
                         .doc = "E_s"};
inline constexpr Key kDop{.name = "outer_diameter_primary_mm",
                          .unit = "mm",
                          .range = kTubeDiameterMm,
                          .fallback = core::m_to_mm(kModel.outer_diameter_primary_m),
                          .doc = "d_op"};
inline constexpr Key kDip{.name = "inner_diameter_primary_mm",
                          .unit = "mm",
                          .range = kTubeDiameterMm,
                          .fallback = core::m_to_mm(kModel.inner_diameter_primary_m),
                          .doc = "d_ip",
                          .range_note = "< outer_diameter_primary_mm"};
inline constexpr Key kDos{.name = "outer_diameter_secondary_mm",
                          .unit = "mm",
                          .range = kTubeDiameterMm,
                          .fallback = core::m_to_mm(kModel.outer_diameter_secondary_m),
                          .doc = "d_os"};
inline constexpr Key kDis{.name = "inner_diameter_secondary_mm",
                          .unit = "mm",
                          .range = kTubeDiameterMm,
                          .fallback = core::m_to_mm(kModel.inner_diameter_secondary_m),
                          .doc = "d_is",
                          .range_note = "< outer_diameter_secondary_mm"};
inline constexpr Key kKappa{.name = "kappa",
                            .range = {0.5, 2.0},
                            .fallback = kModel.kappa,
                            .doc = "calibration, Eqs. (32)-(33) (paper's rig: 1.169)",
                            .range_note = "not with calibration.kinematics"};
inline constexpr Key kThetaC{.name = "theta_c_deg",
                             .unit = "deg",
                             .range = {-90.0, 90.0},
                             .fallback = core::rad_to_deg(kModel.theta_c_rad),
                             .doc = "calibration theta_c (paper's rig: 15.21)",
                             .range_note = "not with calibration.kinematics"};
inline constexpr Key kThetaLMin{.name = "theta_l_min_deg",
                                .unit = "deg",
                                .range = {0.0, 90.0, false, true},
                                .fallback = core::rad_to_deg(kModel.theta_L_min_rad),
                                .doc = "most bent theta_L accepted"};
inline constexpr Key kConfiguration{
    .name = "configuration",
    .type = Type::kVariant,
    .default_text = "\"auto\"",
    .doc = "\"auto\" (best sensing for the contact normal) or a table [robot.configuration]",
    .range_note = "\"auto\" or a table"};
inline constexpr Key kTipRadius{.name = "tip_radius_mm",
                                .unit = "mm",
                                .range = {0.05, 50.0},
                                .fallback = 1.5,
                                .doc = "radius of the tip's sphere, for the indentation (modulus) fit"};
inline constexpr Key kRobotKeys[] = {kLength, kPitch,     kDivision,  kEp,           kEs,
                                     kDop,    kDip,       kDos,       kDis,          kKappa,
                                     kThetaC, kThetaLMin, kTipRadius, kConfiguration};
inline constexpr KeyTable kRobotTable{
    "robot", "the robot's model (Table II), the one the force sensing believes", kRobotKeys};

inline constexpr Key kThetaDeg{.name = "theta_deg",
                               .unit = "deg",
                               .range = {0.0, 180.0},
                               .default_text = "(required)",
                               .doc = "theta_L held while probing",
                               .range_note = ">= theta_l_min_deg, not within 2 deg of 90 (straight: rank 1)"};
inline constexpr Key kDeltaDeg{.name = "delta_deg",
                               .unit = "deg",
                               .range = {-360.0, 360.0},
                               .default_text = "(required)",
                               .doc = "delta"};
inline constexpr Key kConfigurationKeys[] = {kThetaDeg, kDeltaDeg};
inline constexpr KeyTable kConfigurationTable{
    "robot.configuration", "a fixed configuration psi held while probing", kConfigurationKeys};

inline constexpr Key kStageRpy{.name = "stage_rpy_deg",
                               .type = Type::kNumbers,
                               .unit = "deg",
                               .range = {-360.0, 360.0},
                               .default_text = "world's mount / (required)",
                               .doc = "R_BS = Rz(yaw) Ry(pitch) Rx(roll): stage frame S in base frame B",
                               .size = 3};
inline constexpr Key kStageOrigin{.name = "stage_origin_mm",
                                  .type = Type::kNumbers,
                                  .unit = "mm",
                                  .range = kPosition,
                                  .default_text = "world's mount / (required)",
                                  .doc = "p_BS_B: origin of S in B",
                                  .size = 3};
inline constexpr Key kContactNormal{.name = "contact_normal",
                                    .type = Type::kNumbers,
                                    .default_text = "R_BS [0, 0, 1]",
                                    .doc = "unit contact normal in B (force of the tissue on the tip)",
                                    .range_note = "normalised, not zero",
                                    .size = 3};
inline constexpr Key kGeometryKeys[] = {kStageRpy, kStageOrigin, kContactNormal};
inline constexpr KeyTable kGeometryTable{"geometry", "the stage frame S in the robot's base frame B",
                                         kGeometryKeys};

}  // namespace palp::rig::keys

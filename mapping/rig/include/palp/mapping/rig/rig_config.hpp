#pragma once
// The rig's configuration: which devices (the [devices] URIs), the stage's travel and rates
// ([stage]), the load cells' calibration ([loadcells]), the robot's model ([robot]), where the
// stage sits in the robot's base frame ([geometry]) and, when the devices are simulated or a
// [simulator] table is given, the simulated world ([simulator], held behind SimulatorSetup:
// simulator_setup.hpp). Read once, by read_rig_config, from the parsed file; a scan
// configuration is this and the scan's own tables (scan_config.hpp). The keys of every table
// are listed once (rig_config_keys.hpp; rig_key_tables(): name, type, unit, range, default,
// doc), in docs/configuration-reference.md; the structs below take their defaults from them.
//
// The rig room is the only one outside app/ and tests/ that knows the simulator exists: the
// URI "sim" is resolved here (DevicesConfig::simulated) and the mixing of simulated and real
// devices refused here, once.

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "palp/config/document.hpp"
#include "palp/config/key_list.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"
#include "palp/mapping/rig/rig_config_keys.hpp"

namespace palp::rig {

using Array2 = std::array<double, 2>;
using Array3 = std::array<double, 3>;

// The simulated world and its faults ([simulator]), defined in simulator_setup.hpp: only the
// rig's own sources, compare and the program see inside.
struct SimulatorSetup;

struct DevicesConfig {
  std::string stage{keys::kStageUri.text_fallback()};
  std::string actuators{keys::kActuatorsUri.text_fallback()};
  std::string loadcells{keys::kLoadCellsUri.text_fallback()};
  bool simulated = true;  // all three are the in-process simulator (mixing is refused)
  bool named = false;     // the file has a [devices] table (else the simulator by default)
  // stage.reset_on_connect: soft-reset the stage when connecting (aborts whatever it runs);
  // by default the driver learns its state with '?' and leaves it as it is.
  bool stage_reset_on_connect = keys::kResetOnConnect.fallback_bool();
  bool all_simulated() const { return simulated; }
};

struct StageLimits {
  Array3 min_mm{0.0, 0.0, 0.0};
  Array3 max_mm{0.0, 0.0, 0.0};
  // Without a simulated world (whose stage's they are then):
  Array3 max_rate_mm_per_min = config::fallback_array<3>(keys::kMaxRate);
  Array3 acceleration_mm_per_s2 = config::fallback_array<3>(keys::kAccel);
};

struct LoadCellCalibration {
  double rate_hz = keys::kRateHz.fallback;  // without a simulated world (its board's then)
  double latency_ms = keys::kLatencyMs.fallback;
  Array3 gain_g_per_count{1.0, 1.0, 1.0};
  Array3 offset_counts{0.0, 0.0, 0.0};
};

struct RobotSetup {
  core::RobotParameters parameters;                                // SI, validated
  double tip_radius_m = core::mm_to_m(keys::kTipRadius.fallback);  // for indentation fits
  std::optional<core::Configuration> configuration;                // empty: "auto"
};

struct GeometryConfig {
  Array3 stage_rpy_deg{0.0, 0.0, 0.0};
  Array3 stage_origin_mm{0.0, 0.0, 0.0};
  core::Vector3 contact_normal_B = core::Vector3::UnitZ();  // unit length

  core::Matrix3 R_BS() const;    // Rz(yaw) Ry(pitch) Rx(roll)
  core::Vector3 p_BS_B() const;  // metres
};

struct RigConfig {
  DevicesConfig devices;
  StageLimits stage;
  LoadCellCalibration loadcells;
  RobotSetup robot;
  GeometryConfig geometry;
  // The simulated world, read once: when the devices are simulated or a [simulator] table is
  // given (e.g. simulated servers over TCP); null otherwise.
  std::shared_ptr<const SimulatorSetup> simulator;
};

// Reads the rig's tables of a parsed scan configuration (the file's other tables are the
// caller's: it rejects the unknown ones). Throws core::ConfigError naming the dotted key.
RigConfig read_rig_config(const config::Document& document);

// Whether a device URI is the in-process simulator ("sim" or "sim:<device>").
bool is_simulator_uri(const std::string& uri);

// The root keys of the rig's tables ([devices], [stage], ..., [simulator]), and the key
// lists of those tables and their subtables ([simulator]'s included).
std::span<const config::Key> rig_table_keys();
std::vector<const config::KeyTable*> rig_key_tables();

}  // namespace palp::rig

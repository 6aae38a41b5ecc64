// `palpate calibrate kinematics|loadcells`: the rig's calibrations, measured through its
// devices (or, for the kinematics, from the operator's measurements), fitted by the
// procedures of mapping/scan and stored as calibration records. Nothing is stored unless
// the procedure finished: a stop signal (exit 130), a device failure (exit 3) or bad input
// (exit 2) leaves the database as it was.

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "calibration_command.hpp"
#include "commands.hpp"
#include "database_command.hpp"
#include "device_command.hpp"
#include "flag_values.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/operator_io/operator_prompts.hpp"
#include "palp/devices/operator_io/pulley_loader.hpp"
#include "palp/devices/sim/calibration_weights.hpp"
#include "palp/devices/sim/optical_tracker.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/procedures/calibration_records.hpp"
#include "palp/mapping/procedures/kinematic_calibration.hpp"
#include "palp/mapping/procedures/kinematic_measurements.hpp"
#include "palp/mapping/procedures/load_cell_calibration.hpp"
#include "palp/mapping/rig/device_uris.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "stop_signals.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

struct CommonOptions {
  std::string config_path;
  std::string db = kDefaultDb;
  std::optional<std::string> actuators_uri;
  std::optional<std::string> loadcells_uri;
  std::optional<std::string> rig;
  std::optional<std::string> operator_name;
  bool json = false;
};

void add_common(CLI::App& cmd, CommonOptions& o) {
  cmd.add_option("--config", o.config_path,
                 "the rig's scan configuration (TOML): devices, robot, load cells, [simulator]")
      ->required()
      ->check(CLI::ExistingFile);
  cmd.add_option("--db", o.db, "database the calibration is stored in")
      ->capture_default_str()
      ->check(database_path_check());
  cmd.add_option("--actuators", o.actuators_uri,
                 "actuation unit URI instead of the config's (tcp://, serial://)");
  cmd.add_option("--loadcells", o.loadcells_uri, "load-cell board URI instead of the config's");
  cmd.add_option("--rig", o.rig,
                 "the rig's name the record is stored under (default: the config's calibration.rig)")
      ->check(plain_name());
  cmd.add_option("--operator", o.operator_name, "who calibrates (default: the config's scan.operator)")
      ->check(plain_name());
  cmd.add_flag("--json", o.json, "print one JSON object");
}

// The config, with the robot's device URIs the flags name; checked before any device.
scan::ScanConfig load_config(const CommonOptions& o) {
  scan::ScanConfig config = scan::load_scan_config(o.config_path);
  (void)rig::move_devices(config.devices, {std::nullopt, o.actuators_uri, o.loadcells_uri},
                          rig::DeviceScope::kRobot);
  return config;
}

procedures::RecordOrigin origin(const CommonOptions& o, const scan::ScanConfig& config, std::string source) {
  return record_origin(o.rig, o.operator_name, config, std::move(source));
}

rig::OpenedRobot open_robot(const scan::ScanConfig& config) {
  auto opened = rig::open_robot_only(config);
  if (!opened) throw DeviceFailure(opened.error());
  return std::move(*opened);
}

// A procedure's failure: a stop is exit 130 with nothing stored, anything else a device failure.
int failed(const devices::DeviceError& error, CommandContext& ctx) {
  if (error.kind == devices::DeviceErrorKind::kInterrupted) {
    ctx.err << "palpate: " << error.describe() << "\n";
    return kExitInterrupted;
  }
  throw DeviceFailure(error);
}

// ------------------------------------------------------------------------ kinematics

struct KinematicsOptions {
  CommonOptions common;
  std::optional<std::string> measurements;
  int steps = 9;
  std::vector<double> deltas_deg{0.0, 120.0, 240.0};
  double tracker_noise_deg = devices::sim::kDefaultTrackerNoiseDeg;
  double settle_s = 0.5;
};

void print_kinematics(CommandContext& ctx, const procedures::KinematicCalibrationResult& r, std::int64_t id,
                      const procedures::RecordOrigin& o, bool as_json) {
  const double theta_c_deg = core::rad_to_deg(r.fit.theta_c_rad);
  const double rms_deg = core::rad_to_deg(r.fit.rms_rad);
  if (as_json) {
    ctx.out << json{{"kappa", r.fit.kappa},   {"theta_c_deg", theta_c_deg},
                    {"rms_deg", rms_deg},     {"r_squared", r.fit.r_squared},
                    {"points", r.fit.points}, {"warnings", r.warnings},
                    {"rig", o.rig},           {"source", o.source},
                    {"calibration_id", id}}
                   .dump()
            << "\n";
  } else {
    ctx.out << fmt::format("kinematics calibration {} of rig '{}' ({} from {})\n", id, o.rig,
                           counted(r.fit.points, "pose"), o.source);
    ctx.out << fmt::format("  kappa        {:.4f}\n", r.fit.kappa);
    ctx.out << fmt::format("  theta_c_deg  {:.3f}\n", theta_c_deg);
    ctx.out << fmt::format("  rms_deg      {:.3f}\n", rms_deg);
    ctx.out << fmt::format("  r_squared    {:.6f}\n", r.fit.r_squared);
    ctx.out << "use it in a scan config: [calibration] kinematics = \"latest\" (or " << id << ")\n";
  }
  for (const auto& w : r.warnings) ctx.err << "palpate: warning: " << w << "\n";
}

int run_kinematics(const KinematicsOptions& opt, CommandContext& ctx) {
  const scan::ScanConfig config = load_config(opt.common);
  storage::Database::check_writable(opt.common.db);
  if (opt.measurements) {
    // The operator's measurements: no device is touched.
    auto result =
        procedures::fit_kinematic_points(procedures::load_kinematic_measurements(*opt.measurements));
    const auto o = origin(opt.common, config, *opt.measurements);
    const std::int64_t id = store_calibration(opt.common.db, procedures::kinematics_record(result, o));
    print_kinematics(ctx, result, id, o, opt.common.json);
    return kExitOk;
  }
  const bool simulated = config.devices.simulated;
  if (!simulated && !devices::operator_io::stdin_is_terminal()) {
    throw UsageError(
        "calibrate kinematics: no tracker on this rig and no terminal to type the angles in: give "
        "--measurements FILE.csv");
  }
  std::vector<double> deltas;
  for (double d : opt.deltas_deg) deltas.push_back(core::deg_to_rad(d));
  procedures::KinematicCalibrationOptions options;
  options.poses =
      procedures::default_kinematic_poses(config.robot.parameters.theta_L_min_rad, opt.steps, deltas);
  options.settle_s = opt.settle_s;
  const auto o = origin(opt.common, config, simulated ? "simulated tracker" : "prompt");

  rig::OpenedRobot opened = open_robot(config);
  StopSignalScope signals;
  options.stop = &StopSignalScope::requested();
  std::unique_ptr<devices::TipTracker> tracker;
  std::unique_ptr<devices::operator_io::AngleReader> reader;
  if (opened.simulator) {
    // The simulated rig's tracker measures its true robot; the fit sees only the measurements.
    tracker = std::make_unique<devices::sim::OpticalTracker>(opened.simulator->world(), opt.tracker_noise_deg,
                                                             opened.simulator->config().world.seed);
    reader = std::make_unique<procedures::TrackerAngleReader>(*tracker);
  } else {
    reader = std::make_unique<devices::operator_io::PromptAngleReader>(std::cin, ctx.err,
                                                                       StopSignalScope::requested());
  }
  auto result = procedures::run_kinematic_calibration(*opened.robot, *opened.clock, *reader, options);
  if (!result) return failed(result.error(), ctx);
  const std::int64_t id = store_calibration(opt.common.db, procedures::kinematics_record(*result, o));
  print_kinematics(ctx, *result, id, o, opt.common.json);
  return kExitOk;
}

void register_kinematics(CLI::App& parent, CommandContext& ctx) {
  auto opt = std::make_shared<KinematicsOptions>();
  CLI::App* cmd = parent.add_subcommand(
      "kinematics",
      "Fit kappa and theta_c of Eq. (32): drive the robot through poses by the nominal model and measure the "
      "actual theta_L (simulator: its tracker; a terminal: typed in; or --measurements FILE.csv)");
  add_common(*cmd, opt->common);
  cmd->add_option(
         "--measurements", opt->measurements,
         "CSV of desired_deg,measured_deg[,delta_deg] (poses commanded by the nominal model): fit it "
         "without touching a device")
      ->check(CLI::ExistingFile);
  cmd->add_option("--steps", opt->steps, "theta_L steps from 90 deg down to robot.theta_l_min_deg")
      ->check(integer_in(8, 1000))
      ->capture_default_str();
  cmd->add_option("--deltas-deg", opt->deltas_deg, "bending-plane angles delta at which the sweep is made")
      ->delimiter(',')
      ->check(decimal_in(-360.0, 360.0));
  cmd->add_option("--tracker-noise-deg", opt->tracker_noise_deg,
                  "simulator only: the simulated tracker's orientation noise (std per axis)")
      ->check(decimal_in(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--settle-s", opt->settle_s, "wait at each pose before measuring it")
      ->check(decimal_in(0.0, 60.0))
      ->capture_default_str();
  cmd->callback([opt, &ctx] { ctx.exit_code = run_kinematics(*opt, ctx); });
}

// ------------------------------------------------------------------------- loadcells

struct LoadCellsOptions {
  CommonOptions common;
  double mass_g = 0.0;
  std::optional<std::string> weights;  // who hangs the masses: sim, operator, or a pulley's URI
  bool yes = false;
  int readings = 400;
  double settle_s = 1.0;
};

void print_load_cells(CommandContext& ctx, const procedures::LoadCellCalibrationResult& r, std::int64_t id,
                      const procedures::RecordOrigin& o, bool as_json) {
  json offsets = json::array(), gains = json::array(), noise = json::array();
  for (const auto& c : r.channels) {
    offsets.push_back(c.offset_counts);
    gains.push_back(c.gain_g_per_count);
    noise.push_back(c.noise_g);
  }
  if (as_json) {
    ctx.out << json{{"offset_counts", offsets}, {"gain_g_per_count", gains}, {"noise_g", noise},
                    {"mass_g", r.mass_g},       {"readings", r.readings},    {"rig", o.rig},
                    {"calibration_id", id}}
                   .dump()
            << "\n";
    return;
  }
  ctx.out << fmt::format("loadcells calibration {} of rig '{}' ({:g} g, {} per level)\n", id, o.rig, r.mass_g,
                         counted(r.readings, "reading"));
  ctx.out << fmt::format("{:>9}  {:>13}  {:>16}  {:>8}\n", "channel", "offset_counts", "gain_g_per_count",
                         "noise_g");
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& c = r.channels[i];
    ctx.out << fmt::format("{:>9}  {:>13.2f}  {:>16.6f}  {:>8.2f}\n", i + 1, c.offset_counts,
                           c.gain_g_per_count, c.noise_g);
  }
  ctx.out << "use it in a scan config: [calibration] loadcells = \"latest\" (or " << id << ")\n";
}

int run_load_cells(const LoadCellsOptions& opt, CommandContext& ctx) {
  const scan::ScanConfig config = load_config(opt.common);
  storage::Database::check_writable(opt.common.db);
  const bool simulated = config.devices.simulated;
  const std::string weights_uri = opt.weights.value_or(rig::default_weights(config));
  const bool by_operator = weights_uri == rig::kOperatorWeights;
  const bool by_simulator = rig::is_simulator_uri(weights_uri);
  if (weights_uri.empty()) throw UsageError("--weights: must not be empty");
  if (by_simulator && !simulated)
    throw UsageError("--weights sim: the built-in simulator hangs the masses only on simulated load cells");
  if (!by_operator && !by_simulator) (void)parse_uri_flag("--weights", weights_uri);
  if (by_operator && !opt.yes && !devices::operator_io::stdin_is_terminal()) {
    throw UsageError(
        "calibrate loadcells: no terminal to confirm each mass on: give --yes (the masses are hung as "
        "asked, without confirming), or --weights URI for a pulley that hangs them");
  }
  const auto o = origin(opt.common, config,
                        by_simulator  ? "simulator"
                        : by_operator ? "operator"
                                      : "pulley " + weights_uri);
  procedures::LoadCellCalibrationOptions options;
  options.mass_g = opt.mass_g;
  options.readings = opt.readings;
  options.settle_s = opt.settle_s;

  rig::OpenedRobot opened = open_robot(config);
  StopSignalScope signals;
  options.stop = &StopSignalScope::requested();
  std::unique_ptr<devices::operator_io::CalibrationWeights> weights;
  if (by_simulator && opened.simulator) {
    weights = std::make_unique<devices::sim::SimulatedWeights>(opened.simulator->world());
  } else if (by_operator) {
    weights = std::make_unique<devices::operator_io::OperatorWeights>(std::cin, ctx.err,
                                                                      StopSignalScope::requested(), !opt.yes);
  } else {
    auto pulley = devices::operator_io::open_pulley_loader(weights_uri);
    if (!pulley) throw DeviceFailure(pulley.error());
    weights = std::move(*pulley);
  }
  auto result =
      procedures::run_load_cell_calibration(opened.robot->load_cells(), *weights, *opened.clock, options);
  if (!result) return failed(result.error(), ctx);
  const std::int64_t id = store_calibration(opt.common.db, procedures::load_cells_record(*result, o));
  print_load_cells(ctx, *result, id, o, opt.common.json);
  return kExitOk;
}

void register_load_cells(CLI::App& parent, CommandContext& ctx) {
  auto opt = std::make_shared<LoadCellsOptions>();
  CLI::App* cmd = parent.add_subcommand(
      "loadcells",
      "Per channel: tare (offset), then a known mass on that backbone (gain g/count), and the reading noise");
  add_common(*cmd, opt->common);
  cmd->add_option(
      "--weights", opt->weights,
      "who hangs the masses: 'operator' (by hand, confirmed at a prompt), or a pulley's URI ('sim', "
      "tcp://... of palpate sim); default: 'sim' with simulated load cells, else 'operator'");
  cmd->add_option("--mass-g", opt->mass_g, "the known mass hung on each backbone in turn (g)")
      ->required()
      ->check(decimal_in(0.001, 100000.0));
  cmd->add_flag("--yes", opt->yes, "hang the masses as asked without confirming each (no terminal needed)");
  cmd->add_option("--readings", opt->readings, "readings averaged at each level (tare, loaded)")
      ->check(integer_in(2, 100000))
      ->capture_default_str();
  cmd->add_option("--settle-s", opt->settle_s, "wait after a mass is hung or taken off")
      ->check(decimal_in(0.0, 600.0))
      ->capture_default_str();
  cmd->callback([opt, &ctx] { ctx.exit_code = run_load_cells(*opt, ctx); });
}

}  // namespace

void register_calibrate_command(CLI::App& app, CommandContext& ctx) {
  CLI::App* cmd =
      app.add_subcommand("calibrate", "Calibrate the rig: the robot's kinematics or the load cells");
  cmd->require_subcommand(1);
  cmd->footer(
      "Exit status: 0 stored; 2 bad arguments or configuration, or an operator step that needs a terminal "
      "(the message names --measurements / --yes); 3 device failure; 4 database failure; 130 stopped by "
      "SIGINT, SIGTERM or SIGHUP (nothing stored).");
  register_kinematics(*cmd, ctx);
  register_load_cells(*cmd, ctx);
}

}  // namespace palp::cli

// `palpate stage ...` and `palpate robot ...`: talk to the XYZ stage and to the robot
// (actuation unit + load-cell board) directly. Units at this edge: mm, mm/min, degrees,
// grams-force. Device failures: one line naming the device and the cause, exit 3. A target
// outside the travel the controller reports is refused before anything is sent (kLimit):
// the device is fine and the request is wrong, so that is a usage error, exit 2.
// `sim` URIs get a simulator of the paper's rig inside this one process (BuiltInSimulator).

#include <array>
#include <initializer_list>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/core/config_error.hpp"
#include "palp/devices/grbl_actuation_unit.hpp"
#include "palp/devices/grbl_stage.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/robot.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::app {
namespace {

using devices::DeviceError;
using nlohmann::json;

constexpr const char* kExitCodesFooter =
    "Exit status: 0 done; 2 bad arguments, or a target outside the travel the controller reports (refused "
    "before anything is sent: the device is fine, the request is not); 3 device failure (unreachable, refused, "
    "timeout, error:N, alarm), one line naming the device and the cause.\n"
    "URI 'sim': a simulator of the paper's rig (the world of fixtures/sim_world.toml, instant clock) built into this "
    "one command; its state is NOT kept between commands. For a simulator that persists, run 'palpate sim' and "
    "pass the tcp:// URIs it prints.\n";

// `hint` names the flags that set the refused request (for kLimit).
int device_failure(CommandContext& ctx, const DeviceError& e, const char* hint = nullptr) {
  if (e.kind == devices::DeviceErrorKind::kLimit) {
    ctx.err << "palpate: " << e.describe() << (hint ? fmt::format(" (refused before sending; check {})", hint) : "")
            << "\n";
    return kExitUsage;
  }
  ctx.err << "palpate: " << e.describe() << "\n";
  return kExitDevice;
}

devices::DeviceUri parse_uri_flag(const char* flag, const std::string& text) {
  try {
    return devices::parse_device_uri(text);
  } catch (const core::ConfigError& e) {
    throw UsageError(fmt::format("{} {}: {}", flag, text, e.reason()));
  }
}

// For the lifetime of one command: the opener of its device URIs. The embedding program's
// (ctx.opener) if it passed one; otherwise, if a device URI is `sim`, the paper's world runs
// in-process on an instant clock and serves it; otherwise the default opener.
// Declare it before the devices: their transports must close before it goes.
class BuiltInSimulator {
 public:
  BuiltInSimulator(CommandContext& ctx, std::initializer_list<const devices::DeviceUri*> uris) {
    if (ctx.opener) {
      opener_ = ctx.opener;
      return;
    }
    bool wants_sim = false;
    for (const auto* u : uris) wants_sim = wants_sim || u->scheme == devices::DeviceUri::Scheme::kSim;
    if (!wants_sim) return;
    devices::sim::SimulatorConfig config;
    config.world = devices::sim::paper_world_config();
    config.world.clock.mode = devices::sim::ClockMode::kInstant;  // moves and readings need no waiting
    simulator_ = std::make_unique<devices::sim::Simulator>(config);
    opener_ = &simulator_->opener();
    ctx.err << "palpate: using the built-in simulator (paper world, instant clock); its state is not kept "
               "between commands\n";
  }
  BuiltInSimulator(const BuiltInSimulator&) = delete;
  BuiltInSimulator& operator=(const BuiltInSimulator&) = delete;

  const devices::TransportOpener& opener() const { return *opener_; }

 private:
  std::unique_ptr<devices::sim::Simulator> simulator_;
  const devices::TransportOpener* opener_ = &devices::default_transport_opener();
};

// ---------------------------------------------------------------------------- stage

struct StageFlags {
  std::string uri;
  bool json = false;
  std::optional<std::string> boot_alarm;  // default per command: "report" for status, else "unlock"
  std::string sync = "dwell";
  std::optional<double> x, y, z;
  bool relative = false;
  double feed_mm_per_min = 600.0;
};

constexpr const char* kStageUriHelp =
    "stage URI: tcp://HOST:PORT, serial:///dev/ttyUSB0?baud=115200, or sim (built-in simulator, state not kept "
    "between commands)";

void add_stage_uri(CLI::App& cmd, StageFlags& f) {
  cmd.add_option("--stage", f.uri, kStageUriHelp)->required();
  cmd.add_flag("--json", f.json, "print one JSON object");
  cmd.footer(kExitCodesFooter);
}

void add_stage_common(CLI::App& cmd, StageFlags& f, bool status_command) {
  add_stage_uri(cmd, f);
  if (status_command) {
    cmd.add_option("--boot-alarm", f.boot_alarm,
                   "if the controller is locked in alarm: report (default: print state Alarm, position_lost true, "
                   "change nothing), unlock, home, or refuse (exit 3)")
        ->check(CLI::IsMember({"report", "unlock", "home", "refuse"}));
  } else {
    cmd.add_option("--boot-alarm", f.boot_alarm,
                   "if the controller is locked in alarm: unlock (default), home or refuse (exit 3)")
        ->check(CLI::IsMember({"unlock", "home", "refuse"}));
  }
  cmd.add_option("--sync", f.sync, "wait for motion by dwell (G4 P0) or poll (status at 5 Hz)")
      ->check(CLI::IsMember({"dwell", "poll"}))
      ->capture_default_str();
}

void add_axes(CLI::App& cmd, StageFlags& f, const char* what) {
  cmd.add_option("--x", f.x, fmt::format("X {} (mm)", what));
  cmd.add_option("--y", f.y, fmt::format("Y {} (mm)", what));
  cmd.add_option("--z", f.z, fmt::format("Z {} (mm)", what));
  cmd.add_option("--feed", f.feed_mm_per_min, "feed rate (mm/min)")->capture_default_str();
}

devices::GrblStageOptions stage_options(const StageFlags& f, const std::string& boot_alarm) {
  devices::GrblStageOptions o;
  o.grbl.boot_alarm = devices::parse_boot_alarm_policy(boot_alarm);
  o.grbl.sync = f.sync == "poll" ? devices::SyncMode::kPoll : devices::SyncMode::kDwell;
  o.default_feed_mm_per_min = f.feed_mm_per_min;
  return o;
}

devices::AxisTargets targets_of(const StageFlags& f, const char* command) {
  devices::AxisTargets t;
  t.x_mm = f.x;
  t.y_mm = f.y;
  t.z_mm = f.z;
  if (t.empty()) throw UsageError(fmt::format("{}: give at least one of --x, --y, --z", command));
  if (!(f.feed_mm_per_min > 0.0)) throw UsageError(fmt::format("--feed {} must be positive", f.feed_mm_per_min));
  return t;
}

// After a reset GRBL does not repeat the alarm code; a controller still locked in alarm
// (stopped while moving, hard limit, homing required) has no trusted position until homed
// or unlocked, so that is reported as position lost too.
void print_stage_status(CommandContext& ctx, devices::GrblController& grbl, const devices::GrblSnapshot& s,
                        bool as_json) {
  const auto& m = s.mpos_mm;
  const bool lost = grbl.position_lost() || s.status.state == devices::GrblState::kAlarm;
  if (as_json) {
    json j{{"state", devices::to_string(s.status.state)},
           {"mpos_mm", {m[0], m[1], m[2]}},
           {"position_lost", lost},
           {"banner", grbl.banner()}};
    if (s.status.substate >= 0) j["substate"] = s.status.substate;
    if (grbl.last_wco_mm()) {
      const auto& w = *grbl.last_wco_mm();
      j["wco_mm"] = {w[0], w[1], w[2]};
    }
    if (s.status.feed_mm_per_min) j["feed_mm_per_min"] = *s.status.feed_mm_per_min;
    if (!s.status.pins.empty()) j["pins"] = s.status.pins;
    ctx.out << j.dump() << "\n";
  } else {
    ctx.out << fmt::format("{} X={:.3f} Y={:.3f} Z={:.3f} mm{}\n", devices::to_string(s.status.state), m[0], m[1], m[2],
                           lost ? " (position lost: home or unlock)" : "");
  }
}

// Opens the stage and connects. `action` runs on the connected controller (null for a
// plain status); then the status is printed.
template <typename Action>
void with_stage(CommandContext& ctx, const StageFlags& f, const char* default_boot_alarm, const char* hint,
                Action action) {
  const auto uri = parse_uri_flag("--stage", f.uri);
  const std::string policy = f.boot_alarm.value_or(default_boot_alarm);
  const bool report_alarm = policy == "report";
  BuiltInSimulator sim(ctx, {&uri});
  devices::TransportOptions topts;
  topts.device = "stage";
  auto transport = sim.opener().open(uri, topts);
  if (!transport) {
    ctx.exit_code = device_failure(ctx, transport.error());
    return;
  }
  devices::GrblStage stage(std::move(*transport), sim.opener().clock_for(uri),
                           stage_options(f, report_alarm ? "refuse" : policy));
  auto& grbl = stage.controller();
  if (auto c = stage.connect(); !c) {
    // "report": the refused boot alarm is the answer, from the status connect() just read.
    if (report_alarm && c.error().kind == devices::DeviceErrorKind::kAlarm && grbl.last_snapshot()) {
      print_stage_status(ctx, grbl, *grbl.last_snapshot(), f.json);
      ctx.exit_code = kExitOk;
      return;
    }
    ctx.exit_code = device_failure(ctx, c.error());
    return;
  }
  if (auto s = action(grbl); !s) {
    ctx.exit_code = device_failure(ctx, s.error(), hint);
    return;
  }
  auto st = grbl.status();
  if (!st) {
    ctx.exit_code = device_failure(ctx, st.error());
    return;
  }
  print_stage_status(ctx, grbl, *st, f.json);
  ctx.exit_code = kExitOk;
}

void register_stage(CLI::App& app, CommandContext& ctx) {
  auto flags = std::make_shared<StageFlags>();
  auto* stage = app.add_subcommand("stage", "XYZ stage (GRBL 1.1): status, move, home, unlock, jog, stop");
  stage->require_subcommand(1);
  stage->footer(kExitCodesFooter);
  constexpr const char* kAxesHint = "--x/--y/--z";

  auto* status = stage->add_subcommand(
      "status", "print the machine state and position (MPos, mm); note that connecting soft-resets the controller");
  add_stage_common(*status, *flags, true);
  status->callback([&ctx, flags] {
    with_stage(ctx, *flags, "report", nullptr, [](devices::GrblController&) { return devices::ok(); });
  });

  auto* move = stage->add_subcommand(
      "move", "move (absolute machine coordinates, or --relative) and wait until done; a target outside the "
              "controller's travel is refused before sending (exit 2)");
  add_stage_common(*move, *flags, false);
  add_axes(*move, *flags, "target");
  move->add_flag("--relative", flags->relative, "--x/--y/--z are distances from the current position");
  move->callback([&ctx, flags] {
    const auto t = targets_of(*flags, "move");
    with_stage(ctx, *flags, "unlock", kAxesHint, [&](devices::GrblController& g) {
      return flags->relative ? g.move_by(t, flags->feed_mm_per_min) : g.move_to(t, flags->feed_mm_per_min);
    });
  });

  auto* home = stage->add_subcommand("home", "run the homing cycle ($H; needs homing enabled, $22=1)");
  add_stage_common(*home, *flags, false);
  home->callback([&ctx, flags] {
    with_stage(ctx, *flags, "unlock", nullptr, [](devices::GrblController& g) { return g.home(); });
  });

  auto* unlock = stage->add_subcommand("unlock", "leave the alarm state ($X); the position is then trusted as is");
  add_stage_common(*unlock, *flags, false);
  unlock->callback([&ctx, flags] {
    with_stage(ctx, *flags, "unlock", nullptr, [](devices::GrblController& g) { return g.unlock(); });
  });

  auto* jog = stage->add_subcommand(
      "jog", "jog by --x/--y/--z mm ($J=), returns when the jog is accepted (it keeps running; 'stage stop' ends it)");
  add_stage_common(*jog, *flags, false);
  add_axes(*jog, *flags, "distance");
  jog->callback([&ctx, flags] {
    const auto t = targets_of(*flags, "jog");
    with_stage(ctx, *flags, "unlock", kAxesHint,
               [&](devices::GrblController& g) { return g.jog(t, flags->feed_mm_per_min); });
  });

  auto* stop = stage->add_subcommand(
      "stop", "emergency stop: soft reset now; stopped while moving, the controller stays locked in alarm and a "
              "following status reports the position lost until homed (or unlocked)");
  add_stage_uri(*stop, *flags);
  stop->callback([&ctx, flags] {
    // No connect (it would reset and read settings first): open and reset at once.
    const auto uri = parse_uri_flag("--stage", flags->uri);
    BuiltInSimulator sim(ctx, {&uri});
    devices::TransportOptions topts;
    topts.device = "stage";
    auto t = sim.opener().open(uri, topts);
    if (!t) {
      ctx.exit_code = device_failure(ctx, t.error());
      return;
    }
    devices::GrblControllerOptions o = devices::GrblStageOptions::default_grbl();
    devices::GrblController grbl(std::move(*t), sim.opener().clock_for(uri), o);
    if (auto s = grbl.emergency_stop(); !s) {
      ctx.exit_code = device_failure(ctx, s.error());
      return;
    }
    if (flags->json) {
      ctx.out << json{{"stopped", true}, {"position_lost", true}}.dump() << "\n";
    } else {
      ctx.out << "stage stopped (soft reset); position lost until homed\n";
    }
    ctx.exit_code = kExitOk;
  });
}

// ---------------------------------------------------------------------------- robot

struct RobotFlags {
  std::string actuators_uri;
  std::string loadcells_uri;
  bool json = false;
  std::string boot_alarm = "unlock";
  int samples = 16;
  double theta_deg = 90.0;
  double delta_deg = 0.0;
  double feed_mm_per_min = 120.0;
  double length_mm = 50.0;
  double kappa = 1.0;
  double theta_c_deg = 0.0;
  std::vector<double> offsets_counts{0.0, 0.0, 0.0};
  std::vector<double> gains_g_per_count{1.0, 1.0, 1.0};
};

void add_robot_common(CLI::App& cmd, RobotFlags& f) {
  cmd.add_option("--actuators", f.actuators_uri,
                 "actuation unit URI (GRBL: X,Y,Z = backbones 1,2,3): tcp://, serial:// or sim (built-in "
                 "simulator, state not kept between commands)")
      ->required();
  cmd.add_option("--loadcells", f.loadcells_uri, "load-cell board URI: tcp://, serial:// or sim")->required();
  cmd.footer(kExitCodesFooter);
  cmd.add_flag("--json", f.json, "print one JSON object");
  cmd.add_option("--boot-alarm", f.boot_alarm, "if the actuators boot in alarm: unlock, home or refuse")
      ->check(CLI::IsMember({"unlock", "home", "refuse"}))
      ->capture_default_str();
  cmd.add_option("--samples", f.samples, "load-cell readings to average")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd.add_option("--length-mm", f.length_mm, "backbone length L (Table II: 50)")->capture_default_str();
  cmd.add_option("--kappa", f.kappa, "calibration gain of Eq. (32)")->capture_default_str();
  cmd.add_option("--theta-c-deg", f.theta_c_deg, "calibration offset of Eq. (32)")->capture_default_str();
  cmd.add_option("--offsets", f.offsets_counts, "load-cell offsets, counts (3 values)")->expected(3)->delimiter(',');
  cmd.add_option("--gains", f.gains_g_per_count, "load-cell gains, g/count (3 values)")->expected(3)->delimiter(',');
}

// The robot and, for `sim` URIs, the simulator it talks to (declared first: destroyed last).
struct ConnectedRobot {
  std::unique_ptr<BuiltInSimulator> sim;
  std::unique_ptr<devices::Robot> robot;
  devices::Robot* operator->() const { return robot.get(); }
  explicit operator bool() const { return robot != nullptr; }
};

ConnectedRobot connect_robot(CommandContext& ctx, const RobotFlags& f) {
  core::RobotParameters params = core::table_ii_parameters();
  params.length_m = core::mm_to_m(f.length_mm);
  params.kappa = f.kappa;
  params.theta_c_rad = core::deg_to_rad(f.theta_c_deg);
  params.validate();
  const auto actuators_uri = parse_uri_flag("--actuators", f.actuators_uri);
  const auto loadcells_uri = parse_uri_flag("--loadcells", f.loadcells_uri);
  devices::GrblActuationUnitOptions ao;
  ao.grbl.boot_alarm = devices::parse_boot_alarm_policy(f.boot_alarm);
  ao.default_feed_mm_per_min = f.feed_mm_per_min;
  devices::LoadCellOptions lo;
  for (std::size_t i = 0; i < 3; ++i) lo.calibration[i] = {f.offsets_counts[i], f.gains_g_per_count[i]};
  ConnectedRobot connected;
  connected.sim = std::make_unique<BuiltInSimulator>(ctx, std::initializer_list<const devices::DeviceUri*>{
                                                              &actuators_uri, &loadcells_uri});
  // The actuators' boot-alarm policy is a GRBL option: this command opens the GRBL unit itself.
  auto actuators = devices::open_grbl_actuation_unit(f.actuators_uri, ao, nullptr, connected.sim->opener());
  if (!actuators) {
    ctx.exit_code = device_failure(ctx, actuators.error());
    return connected;
  }
  auto cells = devices::open_load_cell_board(f.loadcells_uri, lo, nullptr, connected.sim->opener());
  if (!cells) {
    ctx.exit_code = device_failure(ctx, cells.error());
    return connected;
  }
  connected.robot = std::make_unique<devices::Robot>(std::move(*actuators), std::move(*cells), params);
  return connected;
}

json vec_json(const core::Vector3& v) { return json::array({v(0), v(1), v(2)}); }

void print_tau(CommandContext& ctx, const devices::TauReading& t, bool as_json) {
  if (as_json) {
    ctx.out << json{{"tau_g", vec_json(t.tau_g)}, {"std_g", vec_json(t.std_g)}, {"samples", t.samples}}.dump() << "\n";
  } else {
    ctx.out << fmt::format("tau_g = [{:.2f}, {:.2f}, {:.2f}]  std_g = [{:.2f}, {:.2f}, {:.2f}]  (n = {})\n", t.tau_g(0),
                           t.tau_g(1), t.tau_g(2), t.std_g(0), t.std_g(1), t.std_g(2), t.samples);
  }
}

void register_robot(CLI::App& app, CommandContext& ctx) {
  auto flags = std::make_shared<RobotFlags>();
  auto* robot = app.add_subcommand("robot", "continuum robot: actuation unit + load cells (status, set, read, tare)");
  robot->require_subcommand(1);
  robot->footer(kExitCodesFooter);

  auto* status = robot->add_subcommand("status", "print q (mm), psi (deg) from the actuators and tau (g)");
  add_robot_common(*status, *flags);
  status->callback([&ctx, flags] {
    auto r = connect_robot(ctx, *flags);
    if (!r) return;
    auto q = r->actuators().joint_positions_m();
    if (!q) {
      ctx.exit_code = device_failure(ctx, q.error());
      return;
    }
    auto psi = r->configuration();
    if (!psi) {
      ctx.exit_code = device_failure(ctx, psi.error());
      return;
    }
    auto tau = r->read_tau(flags->samples);
    if (!tau) {
      ctx.exit_code = device_failure(ctx, tau.error());
      return;
    }
    const core::Vector3 q_mm = *q * 1000.0;
    const double theta = core::rad_to_deg(psi->theta_L_rad);
    const double delta = core::rad_to_deg(psi->delta_rad);
    if (flags->json) {
      ctx.out << json{{"q_mm", vec_json(q_mm)}, {"theta_deg", theta}, {"delta_deg", delta},
                      {"tau_g", vec_json(tau->tau_g)}, {"std_g", vec_json(tau->std_g)}}
                     .dump()
              << "\n";
    } else {
      ctx.out << fmt::format("q_mm = [{:.3f}, {:.3f}, {:.3f}]  theta = {:.2f} deg  delta = {:.2f} deg\n", q_mm(0),
                             q_mm(1), q_mm(2), theta, delta);
      print_tau(ctx, *tau, false);
    }
    ctx.exit_code = kExitOk;
  });

  auto* set = robot->add_subcommand("set", "move the robot to psi = (theta_L, delta) and wait until done");
  add_robot_common(*set, *flags);
  set->add_option("--theta-deg", flags->theta_deg, "theta_L (deg; 90 = straight)")->required();
  set->add_option("--delta-deg", flags->delta_deg, "bending-plane angle delta (deg)")->required();
  set->add_option("--feed", flags->feed_mm_per_min, "actuator feed rate (mm/min)")->capture_default_str();
  set->callback([&ctx, flags] {
    if (!(flags->feed_mm_per_min > 0.0)) throw UsageError(fmt::format("--feed {} must be positive", flags->feed_mm_per_min));
    const core::Configuration psi{core::deg_to_rad(flags->theta_deg), core::deg_to_rad(flags->delta_deg)};
    auto r = connect_robot(ctx, *flags);
    if (!r) return;
    if (auto s = r->set_configuration(psi, flags->feed_mm_per_min); !s) {
      ctx.exit_code = device_failure(ctx, s.error(), "--theta-deg/--delta-deg");
      return;
    }
    auto q = r->actuators().joint_positions_m();
    if (!q) {
      ctx.exit_code = device_failure(ctx, q.error());
      return;
    }
    const core::Vector3 q_mm = *q * 1000.0;
    if (flags->json) {
      ctx.out << json{{"theta_deg", flags->theta_deg}, {"delta_deg", flags->delta_deg}, {"q_mm", vec_json(q_mm)}}.dump()
              << "\n";
    } else {
      ctx.out << fmt::format("psi = ({:.2f}, {:.2f}) deg  q_mm = [{:.3f}, {:.3f}, {:.3f}]\n", flags->theta_deg,
                             flags->delta_deg, q_mm(0), q_mm(1), q_mm(2));
    }
    ctx.exit_code = kExitOk;
  });

  auto* read = robot->add_subcommand("read", "average --samples fresh load-cell readings: tau (g) and std (g)");
  add_robot_common(*read, *flags);
  read->callback([&ctx, flags] {
    auto r = connect_robot(ctx, *flags);
    if (!r) return;
    auto tau = r->read_tau(flags->samples);
    if (!tau) {
      ctx.exit_code = device_failure(ctx, tau.error());
      return;
    }
    print_tau(ctx, *tau, flags->json);
    ctx.exit_code = kExitOk;
  });

  auto* tare = robot->add_subcommand("tare", "zero the load cells; prints the offsets (counts) for --offsets");
  add_robot_common(*tare, *flags);
  tare->callback([&ctx, flags] {
    auto r = connect_robot(ctx, *flags);
    if (!r) return;
    if (auto s = r->tare(flags->samples); !s) {
      ctx.exit_code = device_failure(ctx, s.error());
      return;
    }
    const auto& c = r->load_cells().calibration();
    if (flags->json) {
      ctx.out << json{{"offsets_counts", {c[0].offset_counts, c[1].offset_counts, c[2].offset_counts}}}.dump() << "\n";
    } else {
      ctx.out << fmt::format("offsets (counts): {:.1f},{:.1f},{:.1f}\n", c[0].offset_counts, c[1].offset_counts,
                             c[2].offset_counts);
    }
    ctx.exit_code = kExitOk;
  });
}

}  // namespace

void register_device_commands(CLI::App& app, CommandContext& ctx) {
  register_stage(app, ctx);
  register_robot(app, ctx);
}

}  // namespace palp::app

// `palpate stage ...`: talk to the XYZ stage's GRBL 1.1 controller directly (status, move,
// home, unlock, jog, stop). GRBL on purpose: this command shows status reports, the banner
// and the work offset, and jogs, so it drives GrblStage and its GrblController rather than
// the Positioner a scan sees. Units at this edge: mm, mm/min. Failures and `sim` URIs:
// device_command.hpp.

#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "device_command.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/transport_factory.hpp"
#include "stop_signals.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

struct StageFlags {
  std::string uri;
  bool json = false;
  std::optional<std::string> boot_alarm;  // default per command: "report" for status, else "unlock"
  std::string sync = "dwell";
  bool reset = false;
  std::optional<double> x, y, z;
  bool relative = false;
  double feed_mm_per_min = 600.0;
  bool stop_on_signal = false;  // SIGINT/SIGTERM/SIGHUP hold the move and cancel it, position kept
};

constexpr const char* kStageUriHelp =
    "stage URI: tcp://HOST:PORT, serial:///dev/ttyUSB0?baud=115200, or sim (built-in simulator, state not "
    "kept "
    "between commands)";

void add_stage_uri(CLI::App& cmd, StageFlags& f) {
  cmd.add_option("--stage", f.uri, kStageUriHelp)->required();
  cmd.add_flag("--json", f.json, "print one JSON object");
  cmd.footer(kExitCodesFooter);
}

void add_stage_common(CLI::App& cmd, StageFlags& f, bool status_command) {
  add_stage_uri(cmd, f);
  if (status_command) {
    cmd.add_option(
           "--boot-alarm", f.boot_alarm,
           "if the controller is locked in alarm: report (default: print state Alarm, position_lost true, "
           "change nothing), unlock, home, or refuse (exit 3)")
        ->check(CLI::IsMember({"report", "unlock", "home", "refuse"}));
  } else {
    cmd.add_option("--boot-alarm", f.boot_alarm,
                   "if the controller is locked in alarm: unlock (default), home or refuse (exit 3)")
        ->check(CLI::IsMember({"unlock", "home", "refuse"}));
  }
  cmd.add_flag("--reset", f.reset,
               "soft-reset the controller on connect (aborts whatever it is doing); without it the state is "
               "learnt with '?' and the controller is reset only if it does not answer");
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

devices::grbl::GrblStageOptions stage_options(const StageFlags& f, const std::string& boot_alarm) {
  devices::grbl::GrblStageOptions o;
  o.grbl.boot_alarm = devices::grbl::parse_boot_alarm_policy(boot_alarm);
  o.grbl.sync = f.sync == "poll" ? devices::grbl::SyncMode::kPoll : devices::grbl::SyncMode::kDwell;
  o.grbl.reset_on_connect = f.reset;
  o.grbl.hold_on_stop = f.stop_on_signal;
  o.default_feed_mm_per_min = f.feed_mm_per_min;
  return o;
}

devices::grbl::AxisTargets targets_of(const StageFlags& f, const char* command) {
  devices::grbl::AxisTargets t;
  t.x_mm = f.x;
  t.y_mm = f.y;
  t.z_mm = f.z;
  if (t.empty()) throw UsageError(fmt::format("{}: give at least one of --x, --y, --z", command));
  if (!(f.feed_mm_per_min > 0.0))
    throw UsageError(fmt::format("--feed {} must be positive", f.feed_mm_per_min));
  return t;
}

// After a reset GRBL does not repeat the alarm code; a controller still locked in alarm
// (stopped while moving, hard limit, homing required) has no trusted position until homed
// or unlocked, so that is reported as position lost too.
void print_stage_status(CommandContext& ctx, devices::grbl::GrblController& grbl,
                        const devices::grbl::GrblSnapshot& s, bool as_json) {
  const auto& m = s.mpos_mm;
  const bool lost = grbl.position_lost() || s.status.state == devices::grbl::GrblState::kAlarm;
  if (as_json) {
    json j{{"state", devices::grbl::to_string(s.status.state)},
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
    ctx.out << fmt::format("{} X={:.3f} Y={:.3f} Z={:.3f} mm{}\n", devices::grbl::to_string(s.status.state),
                           m[0], m[1], m[2], lost ? " (position lost: home or unlock)" : "");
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
  const rig::DeviceOpener opener = command_opener(ctx, {uri});
  devices::TransportOptions topts;
  topts.device = "stage";
  auto transport = opener.transport_opener().open(uri, topts);
  if (!transport) {
    throw DeviceFailure(transport.error());
  }
  devices::grbl::GrblStage stage(std::move(*transport), opener.clock_for(uri),
                                 stage_options(f, report_alarm ? "refuse" : policy));
  auto& grbl = stage.controller();
  if (auto c = stage.connect(); !c) {
    // "report": the refused boot alarm is the answer, from the status connect() just read.
    if (report_alarm && c.error().kind == devices::DeviceErrorKind::kAlarm && grbl.last_snapshot()) {
      print_stage_status(ctx, grbl, *grbl.last_snapshot(), f.json);
      ctx.exit_code = kExitOk;
      return;
    }
    throw DeviceFailure(c.error());
  }
  std::optional<StopSignalScope> signals;
  if (f.stop_on_signal) {
    signals.emplace();
    grbl.set_stop_request(&StopSignalScope::requested());
  }
  if (auto s = action(grbl); !s) {
    if (s.error().kind != devices::DeviceErrorKind::kInterrupted)
      throw DeviceFailure(s.error(), hint ? hint : "");
    // Stopped by a signal: held, then cancelled at Hold:0; where it stopped is the answer.
    ctx.err << "palpate: " << s.error().describe() << "\n";
    grbl.set_stop_request(nullptr);
    if (auto st = grbl.status()) print_stage_status(ctx, grbl, *st, f.json);
    ctx.exit_code = kExitInterrupted;
    return;
  }
  auto st = grbl.status();
  if (!st) {
    throw DeviceFailure(st.error());
  }
  print_stage_status(ctx, grbl, *st, f.json);
  ctx.exit_code = kExitOk;
}

}  // namespace

void register_stage_command(CLI::App& app, CommandContext& ctx) {
  auto flags = std::make_shared<StageFlags>();
  auto* stage = app.add_subcommand("stage", "XYZ stage (GRBL 1.1): status, move, home, unlock, jog, stop");
  stage->require_subcommand(1);
  stage->footer(kExitCodesFooter);
  constexpr const char* kAxesHint = "--x/--y/--z";

  auto* status = stage->add_subcommand(
      "status",
      "print the machine state and position (MPos, mm); changes nothing on the controller (no reset, no "
      "unlock) unless --reset or --boot-alarm say so");
  add_stage_common(*status, *flags, true);
  status->callback([&ctx, flags] {
    with_stage(ctx, *flags, "report", nullptr, [](devices::grbl::GrblController&) { return devices::ok(); });
  });

  auto* move = stage->add_subcommand(
      "move",
      "move (absolute machine coordinates, or --relative) and wait until done; a target outside the "
      "controller's travel is refused before sending (exit 2); Ctrl-C (or SIGTERM/SIGHUP) holds the move, "
      "cancels the rest with the position kept, and exits 130");
  add_stage_common(*move, *flags, false);
  add_axes(*move, *flags, "target");
  move->add_flag("--relative", flags->relative, "--x/--y/--z are distances from the current position");
  move->callback([&ctx, flags] {
    const auto t = targets_of(*flags, "move");
    flags->stop_on_signal = true;
    with_stage(ctx, *flags, "unlock", kAxesHint, [&](devices::grbl::GrblController& g) {
      return flags->relative ? g.move_by(t, flags->feed_mm_per_min) : g.move_to(t, flags->feed_mm_per_min);
    });
  });

  auto* home = stage->add_subcommand("home", "run the homing cycle ($H; needs homing enabled, $22=1)");
  add_stage_common(*home, *flags, false);
  home->callback([&ctx, flags] {
    with_stage(ctx, *flags, "unlock", nullptr, [](devices::grbl::GrblController& g) { return g.home(); });
  });

  auto* unlock =
      stage->add_subcommand("unlock", "leave the alarm state ($X); the position is then trusted as is");
  add_stage_common(*unlock, *flags, false);
  unlock->callback([&ctx, flags] {
    with_stage(ctx, *flags, "unlock", nullptr, [](devices::grbl::GrblController& g) { return g.unlock(); });
  });

  auto* jog = stage->add_subcommand("jog",
                                    "jog by --x/--y/--z mm ($J=), returns when the jog is accepted (it keeps "
                                    "running; 'stage stop' ends it)");
  add_stage_common(*jog, *flags, false);
  add_axes(*jog, *flags, "distance");
  jog->callback([&ctx, flags] {
    const auto t = targets_of(*flags, "jog");
    with_stage(ctx, *flags, "unlock", kAxesHint,
               [&](devices::grbl::GrblController& g) { return g.jog(t, flags->feed_mm_per_min); });
  });

  auto* stop = stage->add_subcommand(
      "stop",
      "emergency stop: soft reset now; stopped while moving, the controller stays locked in alarm and a "
      "following status reports the position lost until homed (or unlocked)");
  add_stage_uri(*stop, *flags);
  stop->callback([&ctx, flags] {
    // No connect (it would reset and read settings first): open and reset at once.
    const auto uri = parse_uri_flag("--stage", flags->uri);
    const rig::DeviceOpener opener = command_opener(ctx, {uri});
    devices::TransportOptions topts;
    topts.device = "stage";
    auto t = opener.transport_opener().open(uri, topts);
    if (!t) {
      throw DeviceFailure(t.error());
    }
    devices::grbl::GrblControllerOptions o = devices::grbl::GrblStageOptions::default_grbl();
    devices::grbl::GrblController grbl(std::move(*t), opener.clock_for(uri), o);
    if (auto s = grbl.emergency_stop(); !s) {
      throw DeviceFailure(s.error());
    }
    if (flags->json) {
      ctx.out << json{{"stopped", true}, {"position_lost", true}}.dump() << "\n";
    } else {
      ctx.out << "stage stopped (soft reset); position lost until homed\n";
    }
    ctx.exit_code = kExitOk;
  });
}

}  // namespace palp::cli

// `palpate robot ...`: talk to the robot (actuation unit + load-cell board) directly
// (status, set, read, tare). Units at this edge: mm, mm/min, degrees, grams-force.
// Failures and `sim` URIs: device_command.hpp.

#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "device_command.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/devices/grbl/grbl_actuation_unit.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/robot.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

struct RobotFlags {
  std::string actuators_uri;
  std::string loadcells_uri;
  bool json = false;
  std::optional<std::string> boot_alarm;  // default per command: "report" where it only looks, else "unlock"
  bool reset = false;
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

// `looks_only`: status, read and tare change nothing on the actuators, so an alarm is
// reported as it is unless --boot-alarm says otherwise.
void add_robot_common(CLI::App& cmd, RobotFlags& f, bool looks_only) {
  cmd.add_option("--actuators", f.actuators_uri,
                 "actuation unit URI (GRBL: X,Y,Z = backbones 1,2,3): tcp://, serial:// or sim (built-in "
                 "simulator, state not kept between commands)")
      ->required();
  cmd.add_option("--loadcells", f.loadcells_uri, "load-cell board URI: tcp://, serial:// or sim")->required();
  cmd.footer(kExitCodesFooter);
  cmd.add_flag("--json", f.json, "print one JSON object");
  if (looks_only) {
    cmd.add_option("--boot-alarm", f.boot_alarm,
                   "if the actuators are locked in alarm: report (default: leave them locked), unlock, home "
                   "or refuse")
        ->check(CLI::IsMember({"report", "unlock", "home", "refuse"}));
  } else {
    cmd.add_option("--boot-alarm", f.boot_alarm,
                   "if the actuators are locked in alarm: unlock (default), home or refuse")
        ->check(CLI::IsMember({"unlock", "home", "refuse"}));
  }
  cmd.add_flag(
      "--reset", f.reset,
      "soft-reset the actuators' controller on connect; without it the state is learnt with '?' and the "
      "controller is reset only if it does not answer");
  cmd.add_option("--samples", f.samples, "load-cell readings to average")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd.add_option("--length-mm", f.length_mm, "backbone length L (Table II: 50)")->capture_default_str();
  cmd.add_option("--kappa", f.kappa, "calibration gain of Eq. (32)")->capture_default_str();
  cmd.add_option("--theta-c-deg", f.theta_c_deg, "calibration offset of Eq. (32)")->capture_default_str();
  cmd.add_option("--offsets", f.offsets_counts, "load-cell offsets, counts (3 values)")
      ->expected(3)
      ->delimiter(',');
  cmd.add_option("--gains", f.gains_g_per_count, "load-cell gains, g/count (3 values)")
      ->expected(3)
      ->delimiter(',');
}

// The robot and the opener of its URIs, for `sim` URIs with the simulator it talks to
// (declared first: destroyed last).
struct ConnectedRobot {
  rig::DeviceOpener opener;
  std::unique_ptr<devices::Robot> robot;
  devices::Robot* operator->() const { return robot.get(); }
  explicit operator bool() const { return robot != nullptr; }
};

ConnectedRobot connect_robot(CommandContext& ctx, const RobotFlags& f, bool looks_only) {
  core::RobotParameters params = core::table_ii_parameters();
  params.length_m = core::mm_to_m(f.length_mm);
  params.kappa = f.kappa;
  params.theta_c_rad = core::deg_to_rad(f.theta_c_deg);
  params.validate();
  const auto actuators_uri = parse_uri_flag("--actuators", f.actuators_uri);
  const auto loadcells_uri = parse_uri_flag("--loadcells", f.loadcells_uri);
  devices::grbl::GrblActuationUnitOptions ao;
  ao.grbl.boot_alarm =
      devices::grbl::parse_boot_alarm_policy(f.boot_alarm.value_or(looks_only ? "report" : "unlock"));
  ao.grbl.reset_on_connect = f.reset;
  ao.default_feed_mm_per_min = f.feed_mm_per_min;
  devices::LoadCellOptions lo;
  for (std::size_t i = 0; i < 3; ++i) lo.calibration[i] = {f.offsets_counts[i], f.gains_g_per_count[i]};
  ConnectedRobot connected;
  connected.opener = command_opener(ctx, {actuators_uri, loadcells_uri});
  // The actuators' boot-alarm policy is a GRBL option: this command opens the GRBL unit itself.
  auto actuators = devices::grbl::open_grbl_actuation_unit(f.actuators_uri, ao, nullptr,
                                                           connected.opener.transport_opener());
  if (!actuators) {
    throw DeviceFailure(actuators.error());
    return connected;
  }
  auto cells =
      devices::open_load_cell_board(f.loadcells_uri, lo, nullptr, connected.opener.transport_opener());
  if (!cells) {
    throw DeviceFailure(cells.error());
    return connected;
  }
  connected.robot = std::make_unique<devices::Robot>(std::move(*actuators), std::move(*cells), params);
  return connected;
}

json vec_json(const core::Vector3& v) { return json::array({v(0), v(1), v(2)}); }

void print_tau(CommandContext& ctx, const devices::TauReading& t, bool as_json) {
  if (as_json) {
    ctx.out << json{{"tau_g", vec_json(t.tau_g)}, {"std_g", vec_json(t.std_g)}, {"samples", t.samples}}.dump()
            << "\n";
  } else {
    ctx.out << fmt::format("tau_g = [{:.2f}, {:.2f}, {:.2f}]  std_g = [{:.2f}, {:.2f}, {:.2f}]  (n = {})\n",
                           t.tau_g(0), t.tau_g(1), t.tau_g(2), t.std_g(0), t.std_g(1), t.std_g(2), t.samples);
  }
}

}  // namespace

void register_robot_command(CLI::App& app, CommandContext& ctx) {
  auto flags = std::make_shared<RobotFlags>();
  auto* robot =
      app.add_subcommand("robot", "continuum robot: actuation unit + load cells (status, set, read, tare)");
  robot->require_subcommand(1);
  robot->footer(kExitCodesFooter);

  auto* status = robot->add_subcommand("status", "print q (mm), psi (deg) from the actuators and tau (g)");
  add_robot_common(*status, *flags, true);
  status->callback([&ctx, flags] {
    auto r = connect_robot(ctx, *flags, true);
    if (!r) return;
    auto q = r->actuators().joint_positions_m();
    if (!q) {
      throw DeviceFailure(q.error());
    }
    auto psi = r->configuration();
    if (!psi) {
      throw DeviceFailure(psi.error());
    }
    auto tau = r->read_tau(flags->samples);
    if (!tau) {
      throw DeviceFailure(tau.error());
    }
    const core::Vector3 q_mm = core::m_to_mm(*q);
    const double theta = core::rad_to_deg(psi->theta_L_rad);
    const double delta = core::rad_to_deg(psi->delta_rad);
    if (flags->json) {
      ctx.out << json{{"q_mm", vec_json(q_mm)},
                      {"theta_deg", theta},
                      {"delta_deg", delta},
                      {"tau_g", vec_json(tau->tau_g)},
                      {"std_g", vec_json(tau->std_g)}}
                     .dump()
              << "\n";
    } else {
      ctx.out << fmt::format("q_mm = [{:.3f}, {:.3f}, {:.3f}]  theta = {:.2f} deg  delta = {:.2f} deg\n",
                             q_mm(0), q_mm(1), q_mm(2), theta, delta);
      print_tau(ctx, *tau, false);
    }
    ctx.exit_code = kExitOk;
  });

  auto* set = robot->add_subcommand("set", "move the robot to psi = (theta_L, delta) and wait until done");
  add_robot_common(*set, *flags, false);
  set->add_option("--theta-deg", flags->theta_deg, "theta_L (deg; 90 = straight)")->required();
  set->add_option("--delta-deg", flags->delta_deg, "bending-plane angle delta (deg)")->required();
  set->add_option("--feed", flags->feed_mm_per_min, "actuator feed rate (mm/min)")->capture_default_str();
  set->callback([&ctx, flags] {
    if (!(flags->feed_mm_per_min > 0.0))
      throw UsageError(fmt::format("--feed {} must be positive", flags->feed_mm_per_min));
    const core::Configuration psi{core::deg_to_rad(flags->theta_deg), core::deg_to_rad(flags->delta_deg)};
    auto r = connect_robot(ctx, *flags, false);
    if (!r) return;
    if (auto s = r->set_configuration(psi, flags->feed_mm_per_min); !s) {
      throw DeviceFailure(s.error(), "--theta-deg/--delta-deg");
    }
    auto q = r->actuators().joint_positions_m();
    if (!q) {
      throw DeviceFailure(q.error());
    }
    const core::Vector3 q_mm = core::m_to_mm(*q);
    if (flags->json) {
      ctx.out << json{{"theta_deg", flags->theta_deg},
                      {"delta_deg", flags->delta_deg},
                      {"q_mm", vec_json(q_mm)}}
                     .dump()
              << "\n";
    } else {
      ctx.out << fmt::format("psi = ({:.2f}, {:.2f}) deg  q_mm = [{:.3f}, {:.3f}, {:.3f}]\n",
                             flags->theta_deg, flags->delta_deg, q_mm(0), q_mm(1), q_mm(2));
    }
    ctx.exit_code = kExitOk;
  });

  auto* read =
      robot->add_subcommand("read", "average --samples fresh load-cell readings: tau (g) and std (g)");
  add_robot_common(*read, *flags, true);
  read->callback([&ctx, flags] {
    auto r = connect_robot(ctx, *flags, true);
    if (!r) return;
    auto tau = r->read_tau(flags->samples);
    if (!tau) {
      throw DeviceFailure(tau.error());
    }
    print_tau(ctx, *tau, flags->json);
    ctx.exit_code = kExitOk;
  });

  auto* tare =
      robot->add_subcommand("tare", "zero the load cells; prints the offsets (counts) for --offsets");
  add_robot_common(*tare, *flags, true);
  tare->callback([&ctx, flags] {
    auto r = connect_robot(ctx, *flags, true);
    if (!r) return;
    if (auto s = r->tare(flags->samples); !s) {
      throw DeviceFailure(s.error());
    }
    const auto& c = r->load_cells().calibration();
    if (flags->json) {
      ctx.out << json{{"offsets_counts", {c[0].offset_counts, c[1].offset_counts, c[2].offset_counts}}}.dump()
              << "\n";
    } else {
      ctx.out << fmt::format("offsets (counts): {:.1f},{:.1f},{:.1f}\n", c[0].offset_counts,
                             c[1].offset_counts, c[2].offset_counts);
    }
    ctx.exit_code = kExitOk;
  });
}

}  // namespace palp::cli

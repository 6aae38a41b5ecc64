// palpate stage ... / palpate robot ..., driven in-process through palp::cli::run against a
// simulator served on OS-chosen 127.0.0.1 ports. The CLI waits on a steady clock, so the
// simulator runs on a scaled clock (5 simulated seconds per wall second): moves are real
// motions, just quicker. Ground truth comes from the simulator's World.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/devices/transport_factory.hpp"
#include "test_cli_scan_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

namespace sim = palp::devices::sim;
using nlohmann::json;
using testing::CliResult;
using testing::run_cli;
using WallClock = std::chrono::steady_clock;
using ::testing::HasSubstr;

constexpr double kClockFactor = 5.0;

sim::SimulatorConfig scaled_paper_world() {
  sim::SimulatorConfig c;
  c.world = sim::paper_world_config();
  c.world.clock.mode = sim::ClockMode::kScaled;
  c.world.clock.factor = kClockFactor;
  return c;
}

double seconds_since(WallClock::time_point t0) {
  return std::chrono::duration<double>(WallClock::now() - t0).count();
}

// One line on stderr (the brief's "one line naming the device and the cause").
void expect_one_error_line(const CliResult& r, const std::string& device, const std::string& cause) {
  EXPECT_TRUE(r.out.empty()) << r.out;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr(device + ":"));
  EXPECT_THAT(r.err, HasSubstr(cause));
}

class DeviceCli : public ::testing::Test {
 protected:
  void SetUp() override { start(scaled_paper_world()); }

  void start(const sim::SimulatorConfig& config) {
    sim_.reset();
    sim_ = std::make_unique<sim::Simulator>(config);
    sim_->start_tcp();
    stage_uri_ = sim_->tcp_uri(sim::kStage);
    actuators_uri_ = sim_->tcp_uri(sim::kActuators);
    loadcells_uri_ = sim_->tcp_uri(sim::kLoadCells);
  }

  CliResult stage(const std::string& command, std::vector<std::string> args = {}) {
    args.insert(args.begin(), {"stage", command, "--stage", stage_uri_});
    return run_cli(args);
  }
  json stage_json(const std::string& command, std::vector<std::string> args = {}) {
    args.push_back("--json");
    const CliResult r = stage(command, args);
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? json::parse(r.out) : json{};
  }
  CliResult robot(const std::string& command, std::vector<std::string> args = {}) {
    args.insert(args.begin(),
                {"robot", command, "--actuators", actuators_uri_, "--loadcells", loadcells_uri_});
    return run_cli(args);
  }
  json robot_json(const std::string& command, std::vector<std::string> args = {}) {
    args.push_back("--json");
    const CliResult r = robot(command, args);
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? json::parse(r.out) : json{};
  }

  Eigen::Vector3d stage_truth_mm() { return sim_->world().status(sim::Unit::kStage).position_mm; }

  static void expect_mpos(const json& j, const Eigen::Vector3d& expected_mm, double tol_mm) {
    ASSERT_TRUE(j.contains("mpos_mm")) << j.dump();
    ASSERT_EQ(j["mpos_mm"].size(), 3u);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(j["mpos_mm"][i].get<double>(), expected_mm(i), tol_mm) << "axis " << i;
  }

  std::unique_ptr<sim::Simulator> sim_;
  std::string stage_uri_, actuators_uri_, loadcells_uri_;
};

// ---------------------------------------------------------------------------- stage

TEST_F(DeviceCli, StageStatusJsonMatchesWorld) {
  const json j = stage_json("status");
  EXPECT_EQ(j.at("state"), "Idle");
  EXPECT_FALSE(j.at("position_lost").get<bool>());
  expect_mpos(j, stage_truth_mm(), 1e-3);
  expect_mpos(j, Eigen::Vector3d(50.0, 25.0, 0.0), 1e-3);  // the paper world's power-up position
}

TEST_F(DeviceCli, StageStatusTextNamesStateAndPosition) {
  const CliResult r = stage("status");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("Idle X=50.000 Y=25.000 Z=0.000 mm"));
}

TEST_F(DeviceCli, StageMoveAbsoluteReturnsWhenDoneAtTheTarget) {
  const json j = stage_json("move", {"--x", "60", "--y", "30", "--z", "5", "--feed", "3000"});
  EXPECT_EQ(j.at("state"), "Idle");
  expect_mpos(j, Eigen::Vector3d(60.0, 30.0, 5.0), 1e-3);
  const Eigen::Vector3d truth = stage_truth_mm();
  EXPECT_NEAR(truth.x(), 60.0, 1e-6);
  EXPECT_NEAR(truth.y(), 30.0, 1e-6);
  EXPECT_NEAR(truth.z(), 5.0, 1e-6);
  EXPECT_EQ(sim_->world().status(sim::Unit::kStage).state, sim::StageState::kIdle);
}

TEST_F(DeviceCli, StageMoveRelativeAndSubsetOfAxes) {
  stage_json("move", {"--x", "40", "--y", "20", "--z", "2"});
  const json rel = stage_json("move", {"--relative", "--x", "-5", "--z", "1.5"});
  expect_mpos(rel, Eigen::Vector3d(35.0, 20.0, 3.5), 1e-3);
  const json only_y = stage_json("move", {"--y", "12.25"});
  expect_mpos(only_y, Eigen::Vector3d(35.0, 12.25, 3.5), 1e-3);
  expect_mpos(only_y, stage_truth_mm(), 1e-3);
}

TEST_F(DeviceCli, StageMoveFeedSetsTheSpeed) {
  // 2 mm at 120 mm/min takes at least 1 s of simulated time (plus acceleration); the
  // command can only return once the stage has arrived.
  const auto t0 = sim_->world().now();
  const json slow = stage_json("move", {"--relative", "--x", "2", "--feed", "120"});
  const double slow_s = std::chrono::duration<double>(sim_->world().now() - t0).count();
  expect_mpos(slow, Eigen::Vector3d(52.0, 25.0, 0.0), 1e-3);
  EXPECT_GE(slow_s, 1.0);
  // And the feed is on the wire: a G1 line with F777 is answered error:33 by the fault.
  sim::GrblFaults f;
  f.error_match = sim::LinePattern("^G9[01].* F777(\\.0+)?$");
  f.error_code = 33;
  sim_->set_faults(sim::kStage, f);
  const CliResult r = stage("move", {"--x", "10", "--feed", "777"});
  EXPECT_EQ(r.code, 3);
  expect_one_error_line(r, "stage", "error:33");
  EXPECT_NEAR(stage_truth_mm().x(), 52.0, 1e-6);  // refused: not executed
}

TEST_F(DeviceCli, StageMoveOutsideTravelIsAUsageErrorAndNothingMoves) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--x", "150"}, {"--z", "-1"}, {"--relative", "--y", "40"}}) {
    const CliResult r = stage("move", args);
    EXPECT_EQ(r.code, 2) << args[0] << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_THAT(r.err, HasSubstr("outside the travel"));
    EXPECT_THAT(r.err, HasSubstr("--x/--y/--z"));
  }
  const Eigen::Vector3d truth = stage_truth_mm();
  EXPECT_NEAR(truth.x(), 50.0, 1e-9);
  EXPECT_NEAR(truth.y(), 25.0, 1e-9);
  EXPECT_NEAR(truth.z(), 0.0, 1e-9);
  EXPECT_THAT(run_cli({"stage", "move", "--help"}).out, HasSubstr("refused before sending (exit 2)"));
}

sim::SimulatorConfig homing_world() {
  sim::SimulatorConfig c = scaled_paper_world();
  c.world.stage.homing_enabled = true;
  c.world.stage.initial_mm = {8.0, 6.0, 2.0};  // short homing moves keep the test fast
  c.world.stage.home_mm = {0.0, 0.0, 0.0};
  return c;
}

TEST_F(DeviceCli, StageHomeClearsTheBootAlarm) {
  start(homing_world());
  const json locked = stage_json("status");  // reports, does not unlock
  EXPECT_EQ(locked.at("state"), "Alarm");
  EXPECT_TRUE(locked.at("position_lost").get<bool>());
  EXPECT_EQ(stage_json("status").at("state"), "Alarm");

  const json homed = stage_json("home");
  EXPECT_EQ(homed.at("state"), "Idle");
  EXPECT_FALSE(homed.at("position_lost").get<bool>());
  expect_mpos(homed, Eigen::Vector3d::Zero(), 1e-3);
  EXPECT_TRUE(sim_->world().status(sim::Unit::kStage).homed);
  const json after = stage_json("status");
  EXPECT_EQ(after.at("state"), "Idle");
  EXPECT_FALSE(after.at("position_lost").get<bool>());
}

TEST_F(DeviceCli, StageHomeWithoutHomingEnabledIsADeviceError) {
  const CliResult r = stage("home");
  EXPECT_EQ(r.code, 3);
  expect_one_error_line(r, "stage", "error:5");
}

TEST_F(DeviceCli, StageUnlockLeavesTheAlarm) {
  start(homing_world());
  EXPECT_EQ(stage_json("status").at("state"), "Alarm");
  const json unlocked = stage_json("unlock");
  EXPECT_EQ(unlocked.at("state"), "Idle");
  expect_mpos(unlocked, Eigen::Vector3d(8.0, 6.0, 2.0), 1e-3);
  EXPECT_EQ(stage_json("status").at("state"), "Idle");
  EXPECT_EQ(sim_->world().status(sim::Unit::kStage).state, sim::StageState::kIdle);
}

TEST_F(DeviceCli, StageJogRunsOnAndStopLosesThePositionUntilHomed) {
  start(homing_world());
  // 30 mm at 150 mm/min: 12 s simulated, 2.4 s wall; the jog is accepted at once.
  const json jog = stage_json("jog", {"--x", "30", "--feed", "150"});
  EXPECT_EQ(jog.at("state"), "Jog");
  EXPECT_EQ(sim_->world().status(sim::Unit::kStage).state, sim::StageState::kJog);

  const json stopped = stage_json("stop");
  EXPECT_TRUE(stopped.at("stopped").get<bool>());
  const double x_stop = stage_truth_mm().x();
  EXPECT_GT(x_stop, 8.0 - 1e-9);
  EXPECT_LT(x_stop, 20.0);  // stopped long before the end of the jog (38)
  EXPECT_NE(sim_->world().status(sim::Unit::kStage).state, sim::StageState::kJog);

  for (int i = 0; i < 2; ++i) {  // every following status, not only the first
    const json st = stage_json("status");
    EXPECT_EQ(st.at("state"), "Alarm");
    EXPECT_TRUE(st.at("position_lost").get<bool>());
  }
  const CliResult text = stage("status");
  EXPECT_THAT(text.out, HasSubstr("position lost"));

  EXPECT_FALSE(stage_json("home").at("position_lost").get<bool>());
  const json st = stage_json("status");
  EXPECT_EQ(st.at("state"), "Idle");
  EXPECT_FALSE(st.at("position_lost").get<bool>());
}

// Looking does not touch: a status after a jog sees the jog still running and does not
// stop it; --reset is the way to reset on connect.
TEST_F(DeviceCli, StageStatusDuringAJogLeavesItRunning) {
  // 30 mm at 150 mm/min: 12 s simulated, 2.4 s wall.
  EXPECT_EQ(stage_json("jog", {"--x", "30", "--feed", "150"}).at("state"), "Jog");
  const json first = stage_json("status");
  EXPECT_EQ(first.at("state"), "Jog");
  EXPECT_FALSE(first.at("position_lost").get<bool>());
  const double first_x_mm = first.at("mpos_mm")[0].get<double>();
  ASSERT_TRUE(::palp::testing::wait_until([&] { return stage_truth_mm().x() > first_x_mm + 0.1; }))
      << "the jog did not go on after the first status";
  const json second = stage_json("status");
  EXPECT_EQ(second.at("state"), "Jog");
  EXPECT_GT(second.at("mpos_mm")[0].get<double>(), first.at("mpos_mm")[0].get<double>());
  EXPECT_EQ(sim_->world().status(sim::Unit::kStage).state, sim::StageState::kJog);

  const json reset = stage_json("status", {"--reset"});
  EXPECT_EQ(reset.at("state"), "Alarm");  // reset while jogging: ALARM:3, position lost
  EXPECT_TRUE(reset.at("position_lost").get<bool>());
  EXPECT_NE(sim_->world().status(sim::Unit::kStage).state, sim::StageState::kJog);
}

TEST_F(DeviceCli, RobotReadDoesNotUnlockTheActuators) {
  sim::SimulatorConfig c = scaled_paper_world();
  c.world.actuators.homing_enabled = true;  // boots locked
  start(c);
  EXPECT_EQ(robot("read").code, 0);
  // Still locked: a command told to refuse a locked controller refuses.
  const CliResult set = robot("set", {"--theta-deg", "90", "--delta-deg", "0", "--boot-alarm", "refuse"});
  EXPECT_EQ(set.code, 3) << set.err;
}

TEST_F(DeviceCli, StageStopWhileIdleKeepsThePosition) {
  stage_json("move", {"--x", "30"});
  EXPECT_TRUE(stage_json("stop").at("position_lost").get<bool>());  // the driver cannot know
  const json st = stage_json("status");
  EXPECT_EQ(st.at("state"), "Idle");  // GRBL keeps its position after a reset while idle
  expect_mpos(st, Eigen::Vector3d(30.0, 25.0, 0.0), 1e-3);
}

// ---------------------------------------------------------------------------- robot

core::Configuration deg(double theta_deg, double delta_deg) {
  return {core::deg_to_rad(theta_deg), core::deg_to_rad(delta_deg)};
}

TEST_F(DeviceCli, RobotSetMovesTheActuatorsToTheJointPositions) {
  const json j = robot_json("set", {"--theta-deg", "60", "--delta-deg", "30", "--feed", "600"});
  const Eigen::Vector3d q_mm = core::joint_positions(core::table_ii_parameters(), deg(60, 30)) * 1000.0;
  const Eigen::Vector3d truth_q = sim_->world().status(sim::Unit::kActuators).position_mm;
  ASSERT_EQ(j.at("q_mm").size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(truth_q(i), q_mm(i), 1e-3) << "backbone " << i + 1;
    EXPECT_NEAR(j["q_mm"][i].get<double>(), q_mm(i), 1e-3) << "backbone " << i + 1;
  }
  const core::Configuration psi = sim_->world().psi();
  EXPECT_NEAR(core::rad_to_deg(psi.theta_L_rad), 60.0, 0.05);
  EXPECT_NEAR(core::rad_to_deg(psi.delta_rad), 30.0, 0.05);

  const json st = robot_json("status");
  EXPECT_NEAR(st.at("theta_deg").get<double>(), 60.0, 0.05);
  EXPECT_NEAR(st.at("delta_deg").get<double>(), 30.0, 0.05);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(st["q_mm"][i].get<double>(), q_mm(i), 1e-3);
}

TEST_F(DeviceCli, RobotReadGivesTheTrueTauPlusPretension) {
  robot_json("set", {"--theta-deg", "40", "--delta-deg", "0", "--feed", "600"});
  const Eigen::Vector3d expected_g =
      sim_->world().tau_true_n() / core::kNewtonsPerGramForce +
      Eigen::Vector3d::Constant(sim_->world().config().load_cells.pretension_g);
  ASSERT_GT(expected_g.cwiseAbs().maxCoeff() - 200.0, 20.0);  // bent: tau is not just the pretension
  const json j = robot_json("read", {"--samples", "32"});
  EXPECT_EQ(j.at("samples"), 32);
  ASSERT_EQ(j.at("tau_g").size(), 3u);
  ASSERT_EQ(j.at("std_g").size(), 3u);
  for (int i = 0; i < 3; ++i) {
    // Mean of 32 readings with +-10 g uniform noise, drift up to 2 g, 1 g quantization.
    EXPECT_NEAR(j["tau_g"][i].get<double>(), expected_g(i), 8.0) << "cell " << i + 1;
    const double s = j["std_g"][i].get<double>();
    EXPECT_GT(s, 1.0) << "cell " << i + 1;  // uniform +-10 g: about 5.8 g
    EXPECT_LT(s, 12.0) << "cell " << i + 1;
  }
}

TEST_F(DeviceCli, RobotTarePrintsOffsetsThatZeroTheReading) {
  const Eigen::Vector3d expected_g =
      sim_->world().tau_true_n() / core::kNewtonsPerGramForce +
      Eigen::Vector3d::Constant(sim_->world().config().load_cells.pretension_g);
  const json t = robot_json("tare", {"--samples", "32"});
  ASSERT_EQ(t.at("offsets_counts").size(), 3u);
  std::string offsets;
  for (int i = 0; i < 3; ++i) {
    const double o = t["offsets_counts"][i].get<double>();
    EXPECT_NEAR(o, expected_g(i), 8.0) << "cell " << i + 1;  // gain 1 g/count, offset 0
    offsets += (i ? "," : "") + std::to_string(o);
  }
  const json r = robot_json("read", {"--samples", "32", "--offsets", offsets});
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r["tau_g"][i].get<double>(), 0.0, 8.0) << "cell " << i + 1;
}

// Ctrl-C during `palpate stage move` (a child process, so that it gets the signal): the move
// is held, the rest cancelled at Hold:0 (no alarm, position kept), the command exits 130 with
// where it stopped, and the stage answers afterwards with that position. The signal comes once
// the stage is seen moving (the simulator's truth), whatever the machine's load.
TEST_F(DeviceCli, SigintDuringAStageMoveHoldsItAndKeepsThePosition) {
  // 30 mm at 60 mm/min: 30 s simulated, 6 s wall.
  ::palp::testing::ChildProcess move(::palp::testing::palpate_args(
      {"stage", "move", "--stage", stage_uri_, "--x", "80", "--feed", "60", "--json"}));
  const auto moving_or_ended = [&] {
    return stage_truth_mm().x() > 50.5 || move.wait_for(std::chrono::milliseconds(0)) != -1;
  };
  ASSERT_TRUE(::palp::testing::wait_until(moving_or_ended)) << "the stage never moved";
  ASSERT_EQ(move.wait_for(std::chrono::milliseconds(0)), -1) << "stage move ended before the signal";
  move.send(SIGINT);
  const int code = move.wait_for(std::chrono::seconds(60));
  ASSERT_NE(code, -1) << "stage move ignored SIGINT";
  EXPECT_EQ(code, 130);
  const auto line = move.read_line(std::chrono::seconds(60));
  ASSERT_TRUE(line.has_value()) << "no status after the stop";
  const json stopped = json::parse(*line);
  EXPECT_EQ(stopped.at("state"), "Idle");
  EXPECT_FALSE(stopped.at("position_lost").get<bool>());
  const double x_mm = stopped["mpos_mm"][0].get<double>();
  EXPECT_GT(x_mm, 50.5);
  EXPECT_LT(x_mm, 79.0);
  EXPECT_NEAR(stage_truth_mm().x(), x_mm, 1e-3);
  const json after = stage_json("status");
  EXPECT_EQ(after.at("state"), "Idle");
  EXPECT_FALSE(after.at("position_lost").get<bool>());
  EXPECT_NEAR(after["mpos_mm"][0].get<double>(), x_mm, 1e-3);
}

// ---------------------------------------------------------------------------- failures

std::string closed_port_uri() {
  sim::Simulator s(scaled_paper_world());
  s.start_tcp();
  const std::string uri = s.tcp_uri(sim::kStage);
  s.stop_tcp();
  return uri;
}

TEST_F(DeviceCli, UnreachableDeviceExits3NamingIt) {
  const std::string closed = closed_port_uri();
  const CliResult st = run_cli({"stage", "status", "--stage", closed});
  EXPECT_EQ(st.code, 3);
  expect_one_error_line(st, "stage", "connect");
  const CliResult stop = run_cli({"stage", "stop", "--stage", closed});
  EXPECT_EQ(stop.code, 3);
  expect_one_error_line(stop, "stage", "connect");
  const CliResult act = run_cli({"robot", "read", "--actuators", closed, "--loadcells", loadcells_uri_});
  EXPECT_EQ(act.code, 3);
  expect_one_error_line(act, "actuators", "connect");
  const CliResult cells = run_cli({"robot", "read", "--actuators", actuators_uri_, "--loadcells", closed});
  EXPECT_EQ(cells.code, 3);
  expect_one_error_line(cells, "loadcells", "connect");
}

TEST_F(DeviceCli, InjectedErrorOnAMoveExits3WithTheCode) {
  sim::GrblFaults f;
  f.error_match = sim::LinePattern("^G90 G53 G1");
  f.error_code = 22;
  sim_->set_faults(sim::kStage, f);
  const CliResult r = stage("move", {"--x", "55"});
  EXPECT_EQ(r.code, 3);
  expect_one_error_line(r, "stage", "error:22");
  EXPECT_NEAR(stage_truth_mm().x(), 50.0, 1e-9);
  // One-shot: the next move works again.
  expect_mpos(stage_json("move", {"--x", "55"}), Eigen::Vector3d(55.0, 25.0, 0.0), 1e-3);
}

TEST_F(DeviceCli, AlarmDuringAMoveExits3) {
  sim::GrblFaults f;
  f.alarm_on_move = 1;
  f.alarm_code = 1;
  f.alarm_fraction = 0.5;
  sim_->set_faults(sim::kStage, f);
  const CliResult r = stage("move", {"--x", "70", "--feed", "3000"});
  EXPECT_EQ(r.code, 3);
  expect_one_error_line(r, "stage", "ALARM:1");
  const double x = stage_truth_mm().x();
  EXPECT_GT(x, 51.0);  // stopped half-way
  EXPECT_LT(x, 69.0);
  const json st = stage_json("status");
  EXPECT_EQ(st.at("state"), "Alarm");
  EXPECT_TRUE(st.at("position_lost").get<bool>());
}

TEST_F(DeviceCli, SilentStageTimesOutWithinTheMotionTimeout) {
  sim::GrblFaults f;
  f.silent_match = sim::LinePattern("^G4");  // the completion dwell is never answered
  sim_->set_faults(sim::kStage, f);
  const auto t0 = WallClock::now();
  const CliResult r = stage("move", {"--relative", "--x", "1", "--feed", "3000"});
  const double elapsed = seconds_since(t0);
  EXPECT_EQ(r.code, 3);
  expect_one_error_line(r, "stage", "timeout");
  // '?' keeps answering Idle with the position unchanged: a stall after the 2 s stall timeout
  // (not before it; how long after is the machine's load).
  EXPECT_GE(elapsed, 2.0);
}

TEST_F(DeviceCli, ActuatorFaultAndSilentLoadCellsExit3NamingTheDevice) {
  sim::GrblFaults f;
  f.error_match = sim::LinePattern("G1");
  f.error_code = 24;
  sim_->set_faults(sim::kActuators, f);
  const CliResult set = robot("set", {"--theta-deg", "70", "--delta-deg", "0"});
  EXPECT_EQ(set.code, 3);
  expect_one_error_line(set, "actuators", "error:24");

  sim::LoadCellFaults lf;
  lf.silent_after_lines = 1;
  sim_->set_load_cell_faults(lf);
  const CliResult read = robot("read", {"--samples", "16"});
  EXPECT_EQ(read.code, 3);
  expect_one_error_line(read, "loadcells", "stale");  // after the 0.5 s read timeout
}

TEST_F(DeviceCli, BadArgumentsExit2WithNothingOnStdout) {
  const std::vector<std::vector<std::string>> cases{
      {"stage"},
      {"stage", "status"},                       // --stage missing
      {"stage", "move", "--stage", stage_uri_},  // no axis
      {"stage", "move", "--stage", stage_uri_, "--x", "1", "--feed", "-5"},
      {"stage", "move", "--stage", stage_uri_, "--x", "abc"},
      {"stage", "jog", "--stage", stage_uri_},
      {"stage", "status", "--stage", stage_uri_, "--boot-alarm", "maybe"},
      {"stage", "home", "--stage", stage_uri_, "--boot-alarm", "report"},  // report is for status only
      {"stage", "status", "--stage", "tcp://127.0.0.1"},                   // no port
      {"stage", "status", "--stage", "ftp://x"},
      {"stage", "frobnicate", "--stage", stage_uri_},
      {"robot", "read", "--actuators", actuators_uri_},  // --loadcells missing
      {"robot", "set", "--actuators", actuators_uri_, "--loadcells", loadcells_uri_, "--theta-deg", "60"},
      {"robot", "set", "--actuators", actuators_uri_, "--loadcells", loadcells_uri_, "--theta-deg", "60",
       "--delta-deg", "0", "--feed", "0"},
      {"robot", "read", "--actuators", actuators_uri_, "--loadcells", loadcells_uri_, "--samples", "0"},
      {"robot", "read", "--actuators", actuators_uri_, "--loadcells", loadcells_uri_, "--offsets", "1,2"},
      {"robot", "read", "--actuators", "tcp://:1", "--loadcells", loadcells_uri_},
  };
  for (const auto& args : cases) {
    const CliResult r = run_cli(args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(r.code, 2) << joined << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << joined << "\n" << r.out;
    EXPECT_FALSE(r.err.empty()) << joined;
  }
  EXPECT_THAT(run_cli({"stage", "status", "--stage", "tcp://127.0.0.1"}).err, HasSubstr("--stage"));
  EXPECT_THAT(run_cli({"stage", "move", "--stage", stage_uri_, "--x", "1", "--feed", "-5"}).err,
              HasSubstr("--feed"));
  // Nothing moved.
  EXPECT_NEAR(stage_truth_mm().x(), 50.0, 1e-9);
}

TEST_F(DeviceCli, EverySubcommandHasHelp) {
  for (const char* family : {"stage", "robot"}) {
    for (const char* sub : {"status", "move", "home", "unlock", "jog", "stop", "set", "read", "tare"}) {
      const bool is_stage = std::string(family) == "stage";
      const std::string s(sub);
      const bool exists = is_stage ? (s != "set" && s != "read" && s != "tare")
                                   : (s == "status" || s == "set" || s == "read" || s == "tare");
      if (!exists) continue;
      const CliResult r = run_cli({family, sub, "--help"});
      EXPECT_EQ(r.code, 0) << family << " " << sub;
      EXPECT_THAT(r.out, HasSubstr("not kept between commands")) << family << " " << sub;
      EXPECT_THAT(r.out, HasSubstr("Exit status")) << family << " " << sub;
    }
  }
}

// ---------------------------------------------------------------------------- built-in sim

// Whether a `sim` URI resolves with no simulator of its own (it would through process state).
bool sim_resolves_without_a_simulator() {
  devices::TransportOptions o;
  o.device = "stage";
  return devices::default_transport_opener().open("sim", o).has_value();
}

TEST(DeviceCliBuiltInSim, StageSimRunsTheBuiltInSimulatorForOneCommand) {
  ASSERT_FALSE(sim_resolves_without_a_simulator());
  const CliResult st = run_cli({"stage", "status", "--stage", "sim", "--json"});
  ASSERT_EQ(st.code, 0) << st.err;
  EXPECT_THAT(st.err, HasSubstr("built-in simulator"));
  EXPECT_THAT(st.err, HasSubstr("not kept between commands"));
  const json j = json::parse(st.out);
  EXPECT_EQ(j.at("state"), "Idle");
  EXPECT_NEAR(j["mpos_mm"][0].get<double>(), 50.0, 1e-3);

  const CliResult mv = run_cli({"stage", "move", "--stage", "sim", "--x", "10", "--z", "4", "--json"});
  ASSERT_EQ(mv.code, 0) << mv.err;
  const json m = json::parse(mv.out);
  EXPECT_NEAR(m["mpos_mm"][0].get<double>(), 10.0, 1e-3);
  EXPECT_NEAR(m["mpos_mm"][2].get<double>(), 4.0, 1e-3);
  // A fresh world per command: the move is gone.
  const json again = json::parse(run_cli({"stage", "status", "--stage", "sim", "--json"}).out);
  EXPECT_NEAR(again["mpos_mm"][0].get<double>(), 50.0, 1e-3);
  EXPECT_EQ(run_cli({"stage", "stop", "--stage", "sim"}).code, 0);
  EXPECT_FALSE(sim_resolves_without_a_simulator());  // nothing left behind by a command
}

TEST(DeviceCliBuiltInSim, RobotSimReadsPretensionAndFollowsSet) {
  ASSERT_FALSE(sim_resolves_without_a_simulator());
  const CliResult rd = run_cli({"robot", "read", "--actuators", "sim", "--loadcells", "sim", "--json"});
  ASSERT_EQ(rd.code, 0) << rd.err;
  EXPECT_THAT(rd.err, HasSubstr("built-in simulator"));
  const json j = json::parse(rd.out);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j["tau_g"][i].get<double>(), 200.0, 10.0);  // straight: pretension
  const CliResult set = run_cli({"robot", "set", "--actuators", "sim", "--loadcells", "sim", "--theta-deg",
                                 "60", "--delta-deg", "0", "--json"});
  ASSERT_EQ(set.code, 0) << set.err;
  const Eigen::Vector3d q_mm = core::joint_positions(core::table_ii_parameters(), deg(60, 0)) * 1000.0;
  const json s = json::parse(set.out);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(s["q_mm"][i].get<double>(), q_mm(i), 1e-3);
  EXPECT_FALSE(sim_resolves_without_a_simulator());
}

TEST(DeviceCliBuiltInSim, AnInstalledBackendIsUsedInstead) {
  sim::Simulator s(scaled_paper_world());
  const CliResult mv = run_cli({"stage", "move", "--stage", "sim", "--y", "7", "--json"}, &s.opener());
  ASSERT_EQ(mv.code, 0) << mv.err;
  EXPECT_THAT(mv.err, ::testing::Not(HasSubstr("built-in simulator")));
  EXPECT_NEAR(s.world().status(sim::Unit::kStage).position_mm.y(), 7.0, 1e-6);
}

}  // namespace
}  // namespace palp::cli

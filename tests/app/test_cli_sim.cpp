// `palpate sim`: the real executable as a child process (it installs signal handlers and
// serves until a deadline or a signal), checked from the outside: the three device lines,
// a stage that answers `palpate stage status` while it runs, and how it ends.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "scratch_dir.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using ::palp::testing::ChildProcess;
using ::palp::testing::palpate_args;
using testing::CliResult;
using testing::run_cli;
using WallClock = std::chrono::steady_clock;
using ::testing::HasSubstr;

const std::string kWorld = ::palp::testing::fixture_path("sim_world.toml");

struct DeviceLines {
  std::string clock;  // "realtime", "instant" or "scaled:F"
  std::string stage, actuators, loadcells, weights;
};

// Reads and checks the four device lines `palpate sim` prints first, and the clock line.
DeviceLines read_device_lines(ChildProcess& child) {
  DeviceLines d;
  const std::regex line_re(R"(^(stage|actuators|loadcells|weights) (tcp://127\.0\.0\.1:([0-9]{1,5}))$)");
  const std::vector<std::string> names{"stage", "actuators", "loadcells", "weights"};
  for (const std::string& expected : names) {
    const auto line = child.read_line(std::chrono::seconds(60));
    EXPECT_TRUE(line.has_value()) << "no '" << expected << "' line";
    if (!line) return d;
    std::smatch m;
    EXPECT_TRUE(std::regex_match(*line, m, line_re)) << *line;
    if (m.empty()) return d;
    EXPECT_EQ(m[1].str(), expected);
    const int port = std::stoi(m[3].str());
    EXPECT_GT(port, 0);
    EXPECT_LT(port, 65536);
    (expected == "stage"       ? d.stage
     : expected == "actuators" ? d.actuators
     : expected == "loadcells" ? d.loadcells
                               : d.weights) = m[2].str();
  }
  const auto clock = child.read_line(std::chrono::seconds(60));
  EXPECT_TRUE(clock.has_value()) << "no 'clock' line";
  if (clock && clock->rfind("clock ", 0) == 0) d.clock = clock->substr(6);
  return d;
}

TEST(CliSim, ServesTheThreeDevicesAndStopsByItself) {
  const auto t0 = WallClock::now();
  ChildProcess child(palpate_args({"sim", "--config", kWorld, "--max-seconds", "3", "--clock", "realtime"}));
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.stage.empty());
  EXPECT_NE(d.stage, d.actuators);
  EXPECT_NE(d.actuators, d.loadcells);

  const CliResult st = run_cli({"stage", "status", "--stage", d.stage, "--json"});
  ASSERT_EQ(st.code, 0) << st.err;
  const json j = json::parse(st.out);
  EXPECT_EQ(j.at("state"), "Idle");
  ASSERT_EQ(j.at("mpos_mm").size(), 3u);
  EXPECT_NEAR(j["mpos_mm"][0].get<double>(), 50.0, 1e-3);  // initial_mm of sim_world.toml
  const CliResult rd =
      run_cli({"robot", "read", "--actuators", d.actuators, "--loadcells", d.loadcells, "--json"});
  ASSERT_EQ(rd.code, 0) << rd.err;
  EXPECT_EQ(json::parse(rd.out).at("tau_g").size(), 3u);

  const int code = child.wait_for(std::chrono::seconds(60));
  ASSERT_NE(code, -1) << "palpate sim did not stop after --max-seconds 3";
  EXPECT_EQ(code, 0);
  EXPECT_GE(std::chrono::duration<double>(WallClock::now() - t0).count(), 2.9);  // not before
  // Nothing more on stdout: its end (the pipe closed with the process), not a pause.
  EXPECT_FALSE(child.read_line(std::chrono::seconds(60)).has_value());
  // The servers are gone with it.
  EXPECT_EQ(run_cli({"stage", "status", "--stage", d.stage}).code, 3);
}

// The README's example: a world whose clock is instant, served without --clock. Its hosts are
// other processes, which cannot advance an instant clock, so it is served in real time and
// says so; the load cells then deliver readings.
TEST(CliSim, AnInstantWorldIsServedInRealTimeSoOtherProcessesGetReadings) {
  ChildProcess child(palpate_args({"sim", "--config", kWorld, "--max-seconds", "20"}));
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.loadcells.empty());
  EXPECT_EQ(d.clock, "realtime");
  const CliResult rd =
      run_cli({"robot", "read", "--actuators", d.actuators, "--loadcells", d.loadcells, "--json"});
  ASSERT_EQ(rd.code, 0) << rd.err;
  EXPECT_EQ(json::parse(rd.out).at("tau_g").size(), 3u);
  child.send(SIGTERM);
  EXPECT_NE(child.wait_for(std::chrono::seconds(60)), -1) << "palpate sim ignored SIGTERM";
}

TEST(CliSim, AnExplicitClockIsServedAsAsked) {
  ChildProcess child(palpate_args({"sim", "--config", kWorld, "--max-seconds", "20", "--clock", "scaled:4"}));
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.stage.empty());
  EXPECT_EQ(d.clock, "scaled:4");
  child.send(SIGTERM);
  EXPECT_NE(child.wait_for(std::chrono::seconds(60)), -1) << "palpate sim ignored SIGTERM";
}

void expect_signal_stops_it(int signal_number, int expected_code) {
  ChildProcess child(palpate_args({"sim", "--config", kWorld, "--max-seconds", "30", "--clock", "realtime"}));
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.stage.empty());
  EXPECT_EQ(run_cli({"stage", "status", "--stage", d.stage}).code, 0);
  child.send(signal_number);
  const int code = child.wait_for(std::chrono::seconds(60));
  ASSERT_NE(code, -1) << "palpate sim ignored signal " << signal_number;
  EXPECT_EQ(code, expected_code);
}

TEST(CliSim, SigtermStopsItEarlyWithExit0) { expect_signal_stops_it(SIGTERM, 0); }

TEST(CliSim, SigintStopsItWithExit130) { expect_signal_stops_it(SIGINT, 130); }

// `calibrate loadcells` against the TCP devices of `palpate sim`: its pulley hangs the masses
// (--weights), and the gains come out as the simulated board's true ones.
TEST(CliSim, CalibrateLoadCellsOverTcpHasThePulleyHangTheMasses) {
  const std::string rig = std::string(PALP_FIXTURES_DIR) + "/paper_rig.toml";
  ChildProcess sim(palpate_args({"sim", "--config", rig, "--max-seconds", "60", "--clock", "realtime"}));
  ASSERT_TRUE(sim.started());
  const DeviceLines d = read_device_lines(sim);
  ASSERT_FALSE(d.weights.empty());
  testing::ScratchDir dir;
  const CliResult r = run_cli({"calibrate", "loadcells", "--config", rig, "--db", dir.file("c.db"),
                               "--actuators", d.actuators, "--loadcells", d.loadcells, "--weights", d.weights,
                               "--mass-g", "500", "--readings", "80", "--settle-s", "0.2", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  const double truth[3] = {0.52, 0.47, 0.61};  // [simulator.loadcells] of paper_rig.toml
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(j["gain_g_per_count"][i].get<double>(), truth[i], 0.01 * truth[i]) << i;
  // Without the pulley and without a terminal, nobody hangs the masses: refused, naming --weights.
  testing::ChildSetup no_terminal;
  no_terminal.null_stdin = true;
  const auto no_one =
      testing::run_exe({"calibrate", "loadcells", "--config", rig, "--db", dir.file("c.db"), "--actuators",
                        d.actuators, "--loadcells", d.loadcells, "--mass-g", "500"},
                       dir.file("n"), std::chrono::seconds(30), no_terminal);
  EXPECT_EQ(no_one.code, 2);
  EXPECT_THAT(no_one.err, HasSubstr("--weights"));
}

TEST(CliSim, BadArgumentsExit2WithNothingOnStdout) {
  const std::vector<std::vector<std::string>> cases{
      {"sim"},
      {"sim", "--config", "/nonexistent/world.toml"},
      {"sim", "--config", kWorld, "--max-seconds", "-1"},
      {"sim", "--config", kWorld, "--clock", "fast"},
      {"sim", "--config", kWorld, "--clock", "scaled:0"},
      {"sim", "--config", kWorld, "--clock", "scaled:x"},
      {"sim", "--config", std::string(PALP_FIXTURES_DIR) + "/bad_configs/simulator_unknown_key.toml"},
  };
  for (const auto& args : cases) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.code, 2) << args.back() << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << args.back() << "\n" << r.out;
    EXPECT_FALSE(r.err.empty()) << args.back();
  }
  EXPECT_THAT(run_cli({"sim", "--config", kWorld, "--clock", "scaled:0"}).err, HasSubstr("--clock"));
}

// A clock that would take years of wall time per simulated second is refused, as in a config.
TEST(CliSim, AbsurdClockFactorsExit2) {
  const std::vector<std::vector<std::string>> cases{
      {"sim", "--config", kWorld, "--max-seconds", "1", "--clock", "scaled:1e-300"},
      {"sim", "--config", kWorld, "--max-seconds", "1", "--clock", "scaled:0.0009"},
      {"sim", "--config", std::string(PALP_FIXTURES_DIR) + "/bad_configs/clock_factor_tiny.toml",
       "--max-seconds", "1"},
  };
  for (const auto& args : cases) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.code, 2) << args[2] << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  EXPECT_THAT(run_cli(cases[0]).err, HasSubstr("--clock"));
  EXPECT_THAT(run_cli(cases[2]).err, HasSubstr("simulator.clock.factor"));
}

TEST(CliSim, HelpDescribesTheDeviceLines) {
  const CliResult r = run_cli({"sim", "--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("stage tcp://127.0.0.1:PORT"));
  EXPECT_THAT(r.out, HasSubstr("--max-seconds"));
}

}  // namespace
}  // namespace palp::cli

// `palpate calibrate kinematics|loadcells`, `calibrations`, `calibration show`, and scans that
// run with the stored calibrations, on the simulated paper rig (fixtures/paper_rig.toml).

#include <chrono>
#include <csignal>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using testing::read_fixture;
using testing::replace_once;
using testing::run_cli;
using testing::ScratchDir;
using testing::write_file;

const std::string kRig = std::string(PALP_FIXTURES_DIR) + "/paper_rig.toml";

// The rig's devices somewhere nothing answers: a command that touches them fails (exit 3).
std::string unreachable_rig(ScratchDir& dir) {
  std::string text = read_fixture("paper_rig.toml");
  text = replace_once(text, "stage = \"sim\"\nactuators = \"sim\"\nloadcells = \"sim\"",
                      "stage = \"tcp://127.0.0.1:1\"\nactuators = \"tcp://127.0.0.1:1\"\nloadcells = "
                      "\"tcp://127.0.0.1:1\"");
  const std::string path = dir.file("unreachable.toml");
  write_file(path, text);
  return path;
}

TEST(CliCalibrate, KinematicsOnTheSimulatorFindsThePapersCalibrationAndStoresIt) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  const auto r = run_cli({"calibrate", "kinematics", "--config", kRig, "--db", db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["kappa"].get<double>(), 1.169, 0.01);
  EXPECT_NEAR(j["theta_c_deg"].get<double>(), 15.21, 0.3);
  EXPECT_LT(j["rms_deg"].get<double>(), 0.3);
  EXPECT_GT(j["r_squared"].get<double>(), 0.999);
  EXPECT_EQ(j["points"], 28);
  EXPECT_EQ(j["calibration_id"], 1);

  const auto list = run_cli({"calibrations", "--db", db, "--json"});
  ASSERT_EQ(list.code, 0) << list.err;
  const json l = json::parse(list.out);
  ASSERT_EQ(l["calibrations"].size(), 1u);
  EXPECT_EQ(l["calibrations"][0]["kind"], "kinematics");
  EXPECT_EQ(l["calibrations"][0]["rig"], "default");
  EXPECT_EQ(l["calibrations"][0]["operator"], "palpate demo");
  EXPECT_DOUBLE_EQ(l["calibrations"][0]["values"]["kappa"].get<double>(), j["kappa"].get<double>());

  const auto show = run_cli({"calibration", "show", "1", "--db", db, "--json"});
  ASSERT_EQ(show.code, 0) << show.err;
  const json s = json::parse(show.out);
  EXPECT_EQ(s["measurements"]["poses"].size(), 28u);
  EXPECT_EQ(s["measurements"]["source"], "simulated tracker");
  EXPECT_EQ(s["quality"]["points"], 28);
  const auto text = run_cli({"calibration", "show", "1", "--db", db});
  EXPECT_THAT(text.out, HasSubstr("kappa"));
  EXPECT_THAT(text.out, HasSubstr("rig          default"));
  const auto missing = run_cli({"calibration", "show", "7", "--db", db});
  EXPECT_EQ(missing.code, 2);
  EXPECT_THAT(missing.err, HasSubstr("no calibration 7"));
}

TEST(CliCalibrate, LoadCellsOnTheSimulatorMeasureTheTrueGains) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  const auto r =
      run_cli({"calibrate", "loadcells", "--config", kRig, "--db", db, "--mass-g", "200", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  const double truth[3] = {0.52, 0.47, 0.61};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(j["gain_g_per_count"][i].get<double>(), truth[i], 0.01 * truth[i]) << i;
    EXPECT_GT(j["noise_g"][i].get<double>(), 4.0);
    EXPECT_LT(j["noise_g"][i].get<double>(), 7.5);
  }
  EXPECT_EQ(j["offset_counts"].size(), 3u);
  EXPECT_EQ(j["calibration_id"], 1);
  const auto list = run_cli({"calibrations", "--db", db});
  EXPECT_THAT(list.out, HasSubstr("loadcells"));
  EXPECT_THAT(list.out, HasSubstr("gain_g_per_count"));
}

TEST(CliCalibrate, MeasurementsFileIsFittedWithoutTouchingADevice) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  const std::string csv = dir.file("m.csv");
  // The paper's rig, measured exactly: actual = (desired + 15.21) / 1.169.
  std::string rows = "desired_deg,measured_deg\n";
  for (int d = 90; d >= 0; d -= 10)
    rows += std::to_string(d) + "," + std::to_string((d + 15.21) / 1.169) + "\n";
  write_file(csv, rows);
  const auto r = run_cli({"calibrate", "kinematics", "--config", unreachable_rig(dir), "--db", db,
                          "--measurements", csv, "--rig", "bench-2", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["kappa"].get<double>(), 1.169, 1e-5);
  EXPECT_NEAR(j["theta_c_deg"].get<double>(), 15.21, 1e-4);
  EXPECT_EQ(j["rig"], "bench-2");

  write_file(csv, "desired_deg,measured_deg\n90,90\n80,eighty\n70,71\n");
  const std::string db2 = dir.file("c2.db");
  const auto bad = run_cli({"calibrate", "kinematics", "--config", kRig, "--db", db2, "--measurements", csv});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("m.csv:3: measured_deg must be a finite number"));
  EXPECT_FALSE(std::filesystem::exists(db2));
}

TEST(CliCalibrate, WithoutATerminalTheOperatorStepsNameTheirFlags) {
  ScratchDir dir;
  const std::string config = unreachable_rig(dir);
  const std::string db = dir.file("c.db");
  testing::ChildSetup no_terminal;
  no_terminal.null_stdin = true;
  const auto kin = testing::run_exe({"calibrate", "kinematics", "--config", config, "--db", db},
                                    dir.file("k"), std::chrono::seconds(30), no_terminal);
  EXPECT_EQ(kin.code, 2) << kin.err;
  EXPECT_THAT(kin.err, HasSubstr("--measurements"));
  const auto cells =
      testing::run_exe({"calibrate", "loadcells", "--config", config, "--db", db, "--mass-g", "100"},
                       dir.file("l"), std::chrono::seconds(30), no_terminal);
  EXPECT_EQ(cells.code, 2) << cells.err;
  EXPECT_THAT(cells.err, HasSubstr("--yes"));
  const auto no_mass = run_cli({"calibrate", "loadcells", "--config", config, "--db", db});
  EXPECT_EQ(no_mass.code, 2);
  EXPECT_THAT(no_mass.err, HasSubstr("--mass-g"));
  // With --yes the operator's step is agreed: the devices are reached for (and are not there).
  const auto yes =
      testing::run_exe({"calibrate", "loadcells", "--config", config, "--db", db, "--mass-g", "100", "--yes"},
                       dir.file("y"), std::chrono::seconds(30), no_terminal);
  EXPECT_EQ(yes.code, 3) << yes.err;
  EXPECT_FALSE(std::filesystem::exists(db));
}

TEST(CliCalibrate, SigintStopsItStraightAndStoresNothing) {
  ScratchDir dir;
  // Real time: each pose takes its move and 0.5 s of settling.
  std::string text = replace_once(read_fixture("paper_rig.toml"), "[simulator.clock]\nmode = \"instant\"",
                                  "[simulator.clock]\nmode = \"realtime\"");
  const std::string config = dir.file("realtime.toml");
  write_file(config, text);
  const std::string db = dir.file("c.db");
  testing::Child child({PALP_PALPATE_EXE, "calibrate", "kinematics", "--config", config, "--db", db},
                       dir.file("run.out"), dir.file("run.err"));
  // Once it handles SIGINT (a default-action SIGINT would end it too, but store nothing by luck).
  ASSERT_TRUE(::palp::testing::wait_until([&] {
    return child.catches(SIGINT) || child.wait_for(std::chrono::milliseconds(0)) != -1;
  })) << "it never installed its SIGINT handler";
  ASSERT_EQ(child.wait_for(std::chrono::milliseconds(0)), -1) << testing::read_file(dir.file("run.err"));
  child.send(SIGINT);
  const int code = child.wait_for(std::chrono::seconds(60));
  EXPECT_EQ(code, 130) << testing::read_file(dir.file("run.err"));
  EXPECT_THAT(testing::read_file(dir.file("run.err")), HasSubstr("nothing stored"));
  // Nothing was stored: the database was never even created.
  EXPECT_FALSE(std::filesystem::exists(db));
}

TEST(CliCalibrate, ScansRecordTheCalibrationsTheyRanWith) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  // A small region: a few points are enough to record the ids.
  std::string text =
      replace_once(read_fixture("paper_rig_calibrated.toml"), "size_mm = [80, 25]", "size_mm = [2, 1]");
  const std::string config = dir.file("calibrated.toml");
  write_file(config, text);
  const auto before = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
  EXPECT_EQ(before.code, 2);
  EXPECT_THAT(before.err, HasSubstr("calibration.kinematics: no kinematics calibration of rig 'default'"))
      << before.err;
  ASSERT_EQ(run_cli({"calibrate", "kinematics", "--config", kRig, "--db", db}).code, 0);
  ASSERT_EQ(run_cli({"calibrate", "loadcells", "--config", kRig, "--db", db, "--mass-g", "200"}).code, 0);
  const auto scan = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(scan.code, 0) << scan.err;
  const auto show = run_cli({"show", "1", "--db", db, "--json"});
  ASSERT_EQ(show.code, 0) << show.err;
  const json s = json::parse(show.out);
  EXPECT_EQ(s["scan"]["calibrations"]["kinematics"], 1);
  EXPECT_EQ(s["scan"]["calibrations"]["loadcells"], 2);
  const auto text_show = run_cli({"show", "1", "--db", db});
  EXPECT_THAT(text_show.out, HasSubstr("calibration kinematics 1, loadcells 2"));
}

}  // namespace
}  // namespace palp::cli

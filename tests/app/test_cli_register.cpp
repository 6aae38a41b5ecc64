// `palpate register` on the simulated paper phantom, and scans that run with the registration:
// the peaks come out at the balls' sample coordinates.

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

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

const std::string kRegistered = std::string(PALP_FIXTURES_DIR) + "/paper_phantom_registered.toml";

TEST(CliRegister, OnTheSimulatorTheCornersGiveTheHalfTurnMount) {
  ScratchDir dir;
  const std::string db = dir.file("r.db");
  const auto r = run_cli({"register", "--config", kRegistered, "--db", db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  // The simulator's mount (phantom.origin_mm = 0, tip at about (95, 40) mm over the stage at
  // theta_L = 60 deg): the stage over the sample's corner is the tip's place, half a turn.
  EXPECT_NEAR(std::abs(j["rotation_deg"].get<double>()), 180.0, 0.3);
  EXPECT_NEAR(j["origin_mm"][0].get<double>(), 95.0, 1.0);
  EXPECT_NEAR(j["origin_mm"][1].get<double>(), 40.0, 1.0);
  // Three marks sighted with 0.1 mm: an over-determined fit with a residual of that size.
  ASSERT_EQ(j["marks"].size(), 3u);
  EXPECT_GT(j["rms_mm"].get<double>(), 0.0);
  EXPECT_LT(j["rms_mm"].get<double>(), 0.3);
  EXPECT_EQ(j["calibration_id"], 1);

  const auto list = run_cli({"calibrations", "--db", db, "--json"});
  ASSERT_EQ(list.code, 0) << list.err;
  const json l = json::parse(list.out);
  ASSERT_EQ(l["calibrations"].size(), 1u);
  EXPECT_EQ(l["calibrations"][0]["kind"], "registration");
  const auto show = run_cli({"calibration", "show", "1", "--db", db, "--json"});
  ASSERT_EQ(show.code, 0) << show.err;
  const json s = json::parse(show.out);
  EXPECT_DOUBLE_EQ(s["values"]["rotation_deg"].get<double>(), j["rotation_deg"].get<double>());
  EXPECT_EQ(s["measurements"]["marks"].size(), 3u);
  EXPECT_DOUBLE_EQ(s["measurements"]["theta_deg"].get<double>(), 60.0);
}

TEST(CliRegister, NoSightingNoiseGivesTheExactMount) {
  ScratchDir dir;
  const auto r = run_cli({"register", "--config", kRegistered, "--db", dir.file("r.db"), "--json",
                          "--sighting-noise-mm", "0", "--mark", "10,5", "--mark", "60,5"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(std::abs(j["rotation_deg"].get<double>()), 180.0, 0.01);
  // Two marks: the stage's 0.001 mm resolution is all that is left.
  EXPECT_LT(j["rms_mm"].get<double>(), 0.002);
  EXPECT_EQ(j["marks"].size(), 2u);
}

TEST(CliRegister, ThenTheScanFindsTheBallsAtTheirSampleCoordinates) {
  ScratchDir dir;
  const std::string db = dir.file("r.db");
  // No registration yet: the config's "latest" has nothing to find.
  const auto before = run_cli({"scan", "--config", kRegistered, "--db", db, "--no-map", "--quiet"});
  EXPECT_EQ(before.code, 2);
  EXPECT_THAT(before.err, HasSubstr("calibration.registration: no registration calibration")) << before.err;
  ASSERT_EQ(run_cli({"register", "--config", kRegistered, "--db", db}).code, 0);
  const auto scan = run_cli({"scan", "--config", kRegistered, "--db", db, "--map-out", dir.file("map.png")});
  ASSERT_EQ(scan.code, 0) << scan.err;
  const auto show = run_cli({"show", "1", "--db", db, "--json"});
  ASSERT_EQ(show.code, 0) << show.err;
  const json s = json::parse(show.out);
  EXPECT_EQ(s["scan"]["calibrations"]["registration"], 1);
  EXPECT_EQ(s["scan"]["coordinates"], "sample");
  ASSERT_EQ(s["maps"].size(), 2u);  // stiffness, then the curves' modulus
  ASSERT_EQ(s["maps"][0]["kind"], "stiffness");
  const json& peaks = s["maps"][0]["peaks"];
  ASSERT_GE(peaks.size(), 3u) << peaks.dump();
  // The balls lie at x = 20, 45, 70 mm, y = 17.5 mm on the sample.
  std::vector<double> xs;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(peaks[i]["y_mm"].get<double>(), 17.5, 0.5) << peaks.dump();
    xs.push_back(peaks[i]["x_mm"].get<double>());
  }
  std::sort(xs.begin(), xs.end());
  EXPECT_NEAR(xs[0], 20.0, 0.5) << peaks.dump();
  EXPECT_NEAR(xs[1], 45.0, 0.5) << peaks.dump();
  EXPECT_NEAR(xs[2], 70.0, 0.5) << peaks.dump();
  // The biggest ball (12.69 mm, at x = 70) has the widest peak.
  double widest_x = 0.0, widest = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    if (peaks[i]["diameter_mm"].get<double>() > widest) {
      widest = peaks[i]["diameter_mm"].get<double>();
      widest_x = peaks[i]["x_mm"].get<double>();
    }
  }
  EXPECT_NEAR(widest_x, 70.0, 0.5);

  // Each sample keeps the stage position it was probed at: the half turn of its sample point.
  const auto csv = run_cli({"export", "1", "--db", db, "--format", "json"});
  ASSERT_EQ(csv.code, 0) << csv.err;
  const json e = json::parse(csv.out);
  const json& first = e["samples"][0];
  EXPECT_DOUBLE_EQ(first["x_mm"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(first["y_mm"].get<double>(), 5.0);
  EXPECT_NEAR(first["stage_x_mm"].get<double>(), 90.0, 1.0);
  EXPECT_NEAR(first["stage_y_mm"].get<double>(), 35.0, 1.0);
  const auto text = run_cli({"show", "1", "--db", db});
  EXPECT_THAT(text.out, HasSubstr("coordinates sample coordinates (registration 1)"));
}

TEST(CliRegister, CoincidentMarksAreRefusedBeforeAnythingMoves) {
  ScratchDir dir;
  const std::string db = dir.file("r.db");
  const auto r =
      run_cli({"register", "--config", kRegistered, "--db", db, "--mark", "10,5", "--mark", "10.5,5"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("marks 1 and 2 coincide"));
  const auto bad =
      run_cli({"register", "--config", kRegistered, "--db", db, "--mark", "10;5", "--mark", "1,1"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--mark: '10;5' is not X,Y")) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(db));
}

TEST(CliRegister, StagePositionsGivenAreFittedWithoutADevice) {
  ScratchDir dir;
  const std::string db = dir.file("r.db");
  std::string text =
      replace_once(read_fixture("paper_phantom_registered.toml"),
                   "stage = \"sim\"\nactuators = \"sim\"\nloadcells = \"sim\"",
                   "stage = \"tcp://127.0.0.1:1\"\nactuators = \"tcp://127.0.0.1:1\"\nloadcells = "
                   "\"tcp://127.0.0.1:1\"");
  const std::string config = dir.file("rig.toml");
  write_file(config, text);
  // A real rig without a terminal: the flag that replaces the operator's sighting is named.
  testing::ChildSetup no_terminal;
  no_terminal.null_stdin = true;
  const auto none =
      testing::run_exe({"register", "--config", config, "--db", db, "--mark", "0,0", "--mark", "90,0"},
                       dir.file("n"), std::chrono::seconds(30), no_terminal);
  EXPECT_EQ(none.code, 2) << none.err;
  EXPECT_THAT(none.err, HasSubstr("--stage-mm"));
  const auto no_marks = testing::run_exe({"register", "--config", config, "--db", db}, dir.file("m"),
                                         std::chrono::seconds(30), no_terminal);
  EXPECT_EQ(no_marks.code, 2) << no_marks.err;
  EXPECT_THAT(no_marks.err, HasSubstr("--mark X,Y"));
  EXPECT_FALSE(std::filesystem::exists(db));

  // Rotated by +30 deg about the corner at (40, 20): stage = R k + o.
  const auto r = run_cli({"register", "--config", config, "--db", db, "--json", "--mark", "0,0", "--mark",
                          "10,0", "--stage-mm", "40,20", "--stage-mm", "48.660254,25"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["rotation_deg"].get<double>(), 30.0, 1e-4);
  EXPECT_NEAR(j["origin_mm"][0].get<double>(), 40.0, 1e-6);
  EXPECT_NEAR(j["origin_mm"][1].get<double>(), 20.0, 1e-6);
  EXPECT_EQ(j["source"], "--stage-mm");
  const auto unequal = run_cli(
      {"register", "--config", config, "--db", db, "--mark", "0,0", "--mark", "10,0", "--stage-mm", "40,20"});
  EXPECT_EQ(unequal.code, 2);
}

TEST(CliRegister, SigintStoresNothing) {
  ScratchDir dir;
  // Real time: each mark takes the stage's move and the settling.
  std::string text =
      replace_once(read_fixture("paper_phantom_registered.toml"), "[simulator.clock]\nmode = \"instant\"",
                   "[simulator.clock]\nmode = \"realtime\"");
  const std::string config = dir.file("realtime.toml");
  write_file(config, text);
  const std::string db = dir.file("r.db");
  testing::Child child({PALP_PALPATE_EXE, "register", "--config", config, "--db", db, "--settle-s", "5"},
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
  EXPECT_FALSE(std::filesystem::exists(db));
}

}  // namespace
}  // namespace palp::cli

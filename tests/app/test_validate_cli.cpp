// `palpate validate` (the paper's Experiment I) and `palpate validations`, end to end: on the
// in-process simulator, over TCP to simulated devices, without a terminal, and interrupted.

#include <signal.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/rig/simulator_setup.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using testing::CliResult;
using ::testing::HasSubstr;
using testing::read_file;
using testing::run_cli;
using testing::ScratchDir;

const std::string kCalibrated = std::string(PALP_FIXTURES_DIR) + "/validate_calibrated.toml";
const std::string kNominal = std::string(PALP_FIXTURES_DIR) + "/validate_nominal.toml";

// The palpate executable with stdin from /dev/null (no terminal) and its output in files.
class Child {
 public:
  Child(std::vector<std::string> args, const ScratchDir& dir)
      : out_(dir.file("child.out")),
        err_(dir.file("child.err")),
        child_(with_exe(std::move(args)), out_, err_, {.null_stdin = true}) {}
  void signal(int sig) const { ::kill(child_.pid(), sig); }
  // The exit code, or -1 if it is still running after `timeout`.
  int wait(std::chrono::seconds timeout) { return child_.wait_for(timeout); }
  std::string err() const { return read_file(err_); }
  std::string out() const { return read_file(out_); }

 private:
  static std::vector<std::string> with_exe(std::vector<std::string> args) {
    args.insert(args.begin(), PALP_PALPATE_EXE);
    return args;
  }
  std::string out_;
  std::string err_;
  testing::Child child_;
};

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

json validate_json(const std::string& config, const ScratchDir& dir, std::vector<std::string> extra = {}) {
  std::vector<std::string> args{"validate", "--config", config, "--db", dir.file("v.db"), "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.code, 0) << r.err;
  return r.code == 0 ? json::parse(r.out) : json::object();
}

TEST(ValidateCli, ACalibratedModelIsWithinThePapersFiguresAndIsStored) {
  ScratchDir dir;
  const json j = validate_json(kCalibrated, dir);
  ASSERT_TRUE(j.contains("rows"));
  ASSERT_EQ(j["rows"].size(), 18u);
  for (const auto& row : j["rows"]) {
    for (const char* key : {"theta_deg", "delta_deg"}) EXPECT_TRUE(row.at(key).is_number());
    for (const char* key : {"actual_g", "sensed_g", "error_g"}) ASSERT_EQ(row.at(key).size(), 2u) << key;
  }
  EXPECT_EQ(j["rows"][0]["theta_deg"], 60.0);
  EXPECT_NEAR(j["rows"][0]["actual_g"][0].get<double>(), 5.39, 0.005);  // Table IV's first row
  EXPECT_NEAR(j["rows"][0]["actual_g"][1].get<double>(), -0.36, 0.005);
  EXPECT_LE(std::abs(j.at("error_mean_g").get<double>()), 0.34);
  EXPECT_LE(j.at("error_std_g").get<double>(), 0.83);
  EXPECT_EQ(j.at("validation_id"), 1);
  EXPECT_TRUE(j.at("kinematics_calibration_id").is_null());
  EXPECT_TRUE(j.at("loadcells_calibration_id").is_null());
  const std::string image = j.at("image");
  EXPECT_EQ(std::filesystem::path(image).filename(), "validation_1.png");
  EXPECT_EQ(read_file(image).substr(1, 3), "PNG");

  const CliResult list = run_cli({"validations", "--db", dir.file("v.db"), "--json"});
  ASSERT_EQ(list.code, 0) << list.err;
  const json l = json::parse(list.out);
  ASSERT_EQ(l["validations"].size(), 1u);
  EXPECT_EQ(l["validations"][0]["rows"], 18);
  EXPECT_EQ(l["validations"][0]["error_std_g"], j["error_std_g"]);
  EXPECT_DOUBLE_EQ(l["validations"][0]["model"]["kappa"].get<double>(), 1.169);
}

TEST(ValidateCli, PrintsATableLikeTableIv) {
  ScratchDir dir;
  const CliResult r = run_cli(
      {"validate", "--config", kCalibrated, "--db", dir.file("v.db"), "--image", dir.file("fig13.png")});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* text : {"theta_L = 60 deg, delta = 0 deg", "theta_L = 30 deg, delta = -90 deg",
                           "theta_L = 45 deg, delta = 135 deg", "actual force", "sensed average",
                           "error (actual - sensed) over 36 components", "fig13.png"}) {
    EXPECT_THAT(r.out, HasSubstr(text)) << text << "\n" << r.out;
  }
  EXPECT_THAT(r.out, HasSubstr("    5.39    -0.36"));
  EXPECT_TRUE(std::filesystem::exists(dir / "fig13.png"));
  const CliResult list = run_cli({"validations", "--db", dir.file("v.db")});
  EXPECT_THAT(list.out, HasSubstr("fig13.png"));
}

TEST(ValidateCli, TheNominalModelOfTheMiscalibratedRobotReportsAClearlyLargerError) {
  ScratchDir dir;
  const json calibrated = validate_json(kCalibrated, dir);
  const json nominal = validate_json(kNominal, dir);
  ASSERT_TRUE(nominal.contains("error_std_g"));
  const double c =
      std::hypot(calibrated["error_mean_g"].get<double>(), calibrated["error_std_g"].get<double>());
  const double n = std::hypot(nominal["error_mean_g"].get<double>(), nominal["error_std_g"].get<double>());
  EXPECT_GT(n, 3.0 * c) << "calibrated " << c << ", nominal " << n;
  EXPECT_GT(nominal["error_std_g"].get<double>(), 0.83);
  EXPECT_DOUBLE_EQ(nominal["model"]["kappa"].get<double>(), 1.0);
  EXPECT_EQ(nominal["validation_id"], 2);
}

// The operator's sequence on a miscalibrated rig: validate (clearly wrong), calibrate the
// kinematics (the simulated tracker), validate with that record: back within the paper's figures,
// and the validation says which record it ran with.
TEST(ValidateCli, AfterCalibratingTheKinematicsTheErrorIsBackWithinThePapersFigures) {
  ScratchDir dir;
  const json before = validate_json(kNominal, dir);
  ASSERT_TRUE(before.contains("error_std_g"));
  EXPECT_GT(before["error_std_g"].get<double>(), 0.83);

  const CliResult cal =
      run_cli({"calibrate", "kinematics", "--config", kNominal, "--db", dir.file("v.db"), "--json"});
  ASSERT_EQ(cal.code, 0) << cal.err;
  const json fit = json::parse(cal.out);
  EXPECT_NEAR(fit["kappa"].get<double>(), 1.169, 0.01);
  EXPECT_NEAR(fit["theta_c_deg"].get<double>(), 15.21, 0.3);

  const json after =
      validate_json(std::string(PALP_FIXTURES_DIR) + "/validate_recorded_calibration.toml", dir);
  ASSERT_TRUE(after.contains("error_std_g"));
  EXPECT_LE(std::abs(after["error_mean_g"].get<double>()), 0.34);
  EXPECT_LE(after["error_std_g"].get<double>(), 0.83);
  EXPECT_EQ(after["kinematics_calibration_id"], fit["calibration_id"]);
  EXPECT_NEAR(after["model"]["kappa"].get<double>(), fit["kappa"].get<double>(), 1e-9);
  EXPECT_TRUE(before["kinematics_calibration_id"].is_null());
}

TEST(ValidateCli, ABadPlanIsRefusedNamingTheKeyBeforeAnythingIsWritten) {
  ScratchDir dir;
  write(dir.file("plan.toml"),
        "repeats = 0\n[[configurations]]\ntheta_deg = 60\ndelta_deg = 0\ndirection_deg = 0\n");
  const CliResult r = run_cli(
      {"validate", "--config", kCalibrated, "--plan", dir.file("plan.toml"), "--db", dir.file("v.db")});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("repeats"));
  EXPECT_FALSE(std::filesystem::exists(dir / "v.db"));
  const CliResult image = run_cli({"validate", "--config", kCalibrated, "--db", dir.file("v.db"), "--image",
                                   dir.file("missing/fig.png")});
  EXPECT_EQ(image.code, 2);
  EXPECT_THAT(image.err, HasSubstr("--image"));
  const CliResult weights =
      run_cli({"validate", "--config", kCalibrated, "--db", dir.file("v.db"), "--weights", "bogus://x"});
  EXPECT_EQ(weights.code, 2);
  EXPECT_THAT(weights.err, HasSubstr("--weights"));
  EXPECT_FALSE(std::filesystem::exists(dir / "v.db"));
}

TEST(ValidateCli, TheOperatorsWeightsNeedATerminalOrYes) {
  ScratchDir dir;
  Child child({"validate", "--config", kCalibrated, "--weights", "operator", "--db", dir.file("v.db")}, dir);
  EXPECT_EQ(child.wait(std::chrono::seconds(30)), 2);
  EXPECT_THAT(child.err(), HasSubstr("--yes"));
  EXPECT_THAT(child.err(), HasSubstr("not a terminal"));
  EXPECT_FALSE(std::filesystem::exists(dir / "v.db"));

  // With --yes the instructions are printed and taken as done: nobody hangs anything on the
  // simulator here, so the sensed force stays near zero and the error is the load itself.
  write(
      dir.file("plan.toml"),
      "repeats = 1\nloads_g = [20]\n[[configurations]]\ntheta_deg = 60\ndelta_deg = 0\ndirection_deg = 0\n");
  Child yes({"validate", "--config", kCalibrated, "--weights", "operator", "--yes", "--plan",
             dir.file("plan.toml"), "--db", dir.file("v.db"), "--json"},
            dir);
  ASSERT_EQ(yes.wait(std::chrono::seconds(60)), 0) << yes.err();
  EXPECT_THAT(yes.err(), HasSubstr("hang 20 g in total on the pulley"));
  const json j = json::parse(yes.out());
  EXPECT_NEAR(j["rows"][0]["error_g"][0].get<double>(), 20.0, 1.5);
}

// Simulated devices in this process, served over loopback TCP in real time, and a config
// that names them (the [simulator] table gives the load cells' calibration).
struct TcpRig {
  explicit TcpRig(const ScratchDir& dir) {
    const scan::ScanConfig fixture = scan::load_scan_config(kCalibrated);
    devices::sim::SimulatorConfig config = rig::simulator_config(fixture);
    config.world.clock.mode = devices::sim::ClockMode::kRealtime;
    sim = std::make_unique<devices::sim::Simulator>(config);
    sim->start_tcp();
    std::string text = read_file(kCalibrated);
    const std::string devices = "stage = \"sim\"\nactuators = \"sim\"\nloadcells = \"sim\"\n";
    text.replace(text.find(devices), devices.size(),
                 "stage = \"" + sim->tcp_uri("stage") + "\"\nactuators = \"" + sim->tcp_uri("actuators") +
                     "\"\nloadcells = \"" + sim->tcp_uri("loadcells") + "\"\n");
    config_path = dir.file("tcp.toml");
    write(config_path, text);
  }
  std::unique_ptr<devices::sim::Simulator> sim;
  std::string config_path;
};

TEST(ValidateCli, WorksWithTheDevicesOfASimulatorOverTcp) {
  ScratchDir dir;
  TcpRig rig(dir);
  write(dir.file("plan.toml"),
        "repeats = 2\nreadings = 8\ntare_readings = 16\nsettle_s = 0.1\nloads_g = [15.4, 45.4]\n"
        "[[configurations]]\ntheta_deg = 45\ndelta_deg = 135\ndirection_deg = 40.6\n");
  const json j = validate_json(rig.config_path, dir,
                               {"--plan", dir.file("plan.toml"), "--weights", rig.sim->tcp_uri("weights")});
  ASSERT_EQ(j["rows"].size(), 2u);
  EXPECT_LT(std::abs(j["rows"][1]["error_g"][0].get<double>()), 1.5);
  EXPECT_LT(std::abs(j["rows"][1]["error_g"][1].get<double>()), 1.5);
  EXPECT_EQ(rig.sim->world().tip_load(), Eigen::Vector3d::Zero());
}

TEST(ValidateCli, SigintTakesTheWeightsOffStoresNothingAndExits130) {
  ScratchDir dir;
  TcpRig rig(dir);
  Child child({"validate", "--config", rig.config_path, "--weights", rig.sim->tcp_uri("weights"), "--db",
               dir.file("v.db")},
              dir);
  // Wait until a weight hangs (the default plan takes about a minute in real time).
  ASSERT_TRUE(::palp::testing::wait_until([&] { return rig.sim->world().tip_load().norm() != 0.0; }))
      << "no weight ever hung: " << child.err();
  child.signal(SIGINT);
  EXPECT_EQ(child.wait(std::chrono::seconds(60)), 130) << child.err();
  EXPECT_THAT(child.err(), HasSubstr("interrupted; nothing stored")) << child.err();
  EXPECT_EQ(rig.sim->world().tip_load(), Eigen::Vector3d::Zero());
  const CliResult list = run_cli({"validations", "--db", dir.file("v.db"), "--json"});
  if (list.code == 0) {
    EXPECT_TRUE(json::parse(list.out)["validations"].empty()) << list.out;
  }
  for (const auto& name : ::palp::testing::names_in(dir.path()))
    EXPECT_THAT(name, ::testing::Not(HasSubstr("validation_")));
}

}  // namespace
}  // namespace palp::cli

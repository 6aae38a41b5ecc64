// `palpate compare`: strategies on one simulated phantom (raster and adaptive by default,
// continuous palpation when asked), as a table and as JSON; bad input exits 2 naming the key or
// the flag, with nothing on stdout.

#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_cli_scan_support.hpp"

namespace palp::cli {
namespace {

using ::testing::HasSubstr;
using testing::read_file;
using testing::run_cli;
using testing::ScratchDir;

const std::string kFixtures = PALP_FIXTURES_DIR;
const std::string kSmall = kFixtures + "/adaptive_small_phantom.toml";

TEST(CompareCommand, JsonHasBothStrategiesWithTheAgreedKeys) {
  const auto r = run_cli({"compare", "--config", kSmall, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);  // one object, nothing else on stdout
  for (const char* strategy : {"raster", "adaptive"}) {
    ASSERT_TRUE(j.contains(strategy)) << r.out;
    const auto& s = j.at(strategy);
    for (const char* key : {"probes", "duration_s", "peaks_found", "max_error_mm", "false_peaks", "missed"}) {
      EXPECT_TRUE(s.contains(key)) << strategy << " lacks " << key;
    }
    EXPECT_EQ(s.at("balls").get<int>(), 2);
    EXPECT_EQ(s.at("errors_mm").size(), 2u);
    EXPECT_EQ(s.at("peaks").size(), s.at("peaks_found").get<std::size_t>());
  }
  const auto& raster = j.at("raster");
  const auto& adaptive = j.at("adaptive");
  EXPECT_EQ(raster.at("probes").get<int>(), 31 * 13);
  EXPECT_LE(4 * adaptive.at("probes").get<int>(), raster.at("probes").get<int>());
  EXPECT_GT(adaptive.at("probes").get<int>(), 0);
  // Simulated physical time: the raster takes minutes on a real rig, the adaptive scan a fraction.
  EXPECT_GT(raster.at("duration_s").get<double>(), 60.0);
  EXPECT_LT(adaptive.at("duration_s").get<double>(), 0.5 * raster.at("duration_s").get<double>());
  for (const auto* s : {&raster, &adaptive}) {
    EXPECT_EQ(s->at("missed").get<int>(), 0);
    EXPECT_EQ(s->at("false_peaks").get<int>(), 0);
    EXPECT_EQ(s->at("peaks_found").get<int>(), 2);
    EXPECT_LE(s->at("max_error_mm").get<double>(), 1.0);
  }
}

TEST(CompareCommand, TablePrintsBothStrategiesAndEveryBall) {
  ScratchDir dir;
  const std::string db = dir.file("kept.db");
  const auto r = run_cli({"compare", "--config", kSmall, "--db", db});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("strategy"));
  EXPECT_THAT(r.out, HasSubstr("\nraster "));
  EXPECT_THAT(r.out, HasSubstr("\nadaptive "));
  EXPECT_THAT(r.out, HasSubstr("% of the probes"));
  EXPECT_THAT(r.out, HasSubstr("adaptive/raster"));
  EXPECT_THAT(r.out, HasSubstr("\n1 "));  // ball rows
  EXPECT_THAT(r.out, HasSubstr("\n2 "));
  // --db keeps both scans, complete, each with its own strategy.
  const auto scans = run_cli({"scans", "--db", db, "--json"});
  ASSERT_EQ(scans.code, 0) << scans.err;
  EXPECT_THAT(scans.out, HasSubstr("raster"));
  EXPECT_THAT(scans.out, HasSubstr("adaptive"));
}

TEST(CompareCommand, BadInputExitsTwoNamingTheProblem) {
  ScratchDir dir;
  {
    const auto r = run_cli({"compare"});
    EXPECT_EQ(r.code, 2);
    EXPECT_THAT(r.err, HasSubstr("--config"));
    EXPECT_TRUE(r.out.empty());
  }
  {
    const std::string bad = dir.file("bad_adaptive.toml");
    std::ofstream(bad) << read_file(kSmall) << "\nthreshold = 3\n";  // lands in [adaptive]
    const auto r = run_cli({"compare", "--config", bad});
    EXPECT_EQ(r.code, 2);
    EXPECT_THAT(r.err, HasSubstr("adaptive.threshold"));
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  {
    const std::string tcp = dir.file("tcp.toml");
    std::ofstream(tcp) << R"([devices]
stage = "tcp://127.0.0.1:1"
actuators = "tcp://127.0.0.1:2"
loadcells = "tcp://127.0.0.1:3"

[simulator]
seed = 1

[region]
origin_mm = [60, 15]
size_mm = [10, 5]
safe_z_mm = 15
)";
    const auto r = run_cli({"compare", "--config", tcp});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr("devices"));
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

TEST(CompareCommand, ContinuousPalpationInATenthOfTheRastersTime) {
  const auto r = run_cli({"compare", "--config", kFixtures + "/paper_phantom.toml", "--strategies",
                          "raster,continuous", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j.contains("adaptive")) << "only the strategies asked for";
  const auto& raster = j.at("raster");
  const auto& continuous = j.at("continuous");
  for (const char* key : {"samples", "duration_s", "peaks_found", "max_error_mm", "false_peaks", "missed"}) {
    EXPECT_TRUE(continuous.contains(key)) << "continuous lacks " << key;
  }
  EXPECT_FALSE(continuous.contains("probes"));
  EXPECT_EQ(raster.at("probes").get<int>(), 81 * 26);
  EXPECT_GT(continuous.at("samples").get<int>(), 81 * 26) << "several readings a grid point";
  EXPECT_LE(continuous.at("duration_s").get<double>(), 0.1 * raster.at("duration_s").get<double>());
  EXPECT_EQ(continuous.at("peaks_found").get<int>(), 3);
  EXPECT_EQ(continuous.at("missed").get<int>(), 0);
  EXPECT_EQ(continuous.at("false_peaks").get<int>(), 0);
  EXPECT_LE(continuous.at("max_error_mm").get<double>(), 0.5);
}

// A turned, curved sample whose region is the sample's: compare takes the registration from the
// database `palpate register` wrote, and scores the peaks where the balls lie on the sample
// ((12, 15) and (27, 15)). Without the registration the region was read as stage coordinates,
// off the sample: every strategy missed both balls (and the raster searched 29 s a point).
TEST(CompareCommand, ARegisteredSampleIsComparedInItsOwnCoordinates) {
  ScratchDir dir;
  const std::string config = kFixtures + "/curved_phantom.toml";
  const std::string db = dir.file("curved.db");
  {
    const auto r = run_cli({"compare", "--config", config, "--strategies", "raster"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr("calibration.registration: chooses a stored record: give --db"));
    EXPECT_EQ(r.out, "");
  }
  ASSERT_EQ(run_cli({"register", "--config", config, "--db", db}).code, 0);
  const auto r =
      run_cli({"compare", "--config", config, "--db", db, "--strategies", "raster,continuous", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* strategy : {"raster", "continuous"}) {
    const auto& s = j.at(strategy);
    EXPECT_EQ(s.at("peaks_found").get<int>(), 2) << strategy;
    EXPECT_EQ(s.at("missed").get<int>(), 0) << strategy;
    EXPECT_EQ(s.at("false_peaks").get<int>(), 0) << strategy;
    EXPECT_LE(s.at("max_error_mm").get<double>(), 0.5) << strategy;
  }
}

TEST(CompareCommand, BadStrategiesExitTwoNamingTheFlag) {
  for (const char* list : {"raster,bogus", "raster,raster", ""}) {
    const auto r = run_cli({"compare", "--config", kSmall, "--strategies", list});
    EXPECT_EQ(r.code, 2) << list;
    EXPECT_THAT(r.err, HasSubstr("--strategies"));
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

TEST(CompareCommand, HelpNamesTheFlags) {
  const auto r = run_cli({"compare", "--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--config"));
  EXPECT_THAT(r.out, HasSubstr("--json"));
  EXPECT_THAT(r.out, HasSubstr("--strategies"));
}

}  // namespace
}  // namespace palp::cli

// `palpate plan`: the raster plan of a configuration, without a device.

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
using testing::run_cli;

const std::string kFixtures = PALP_FIXTURES_DIR;

TEST(CliPlan, JsonForThePaperPhantom) {
  const auto r = run_cli({"plan", "--config", kFixtures + "/paper_phantom.toml", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["points"].is_number_integer());
  EXPECT_EQ(j["points"].get<int>(), 81 * 26);
  EXPECT_EQ(j["nx"].get<int>(), 81);
  EXPECT_EQ(j["ny"].get<int>(), 26);
  EXPECT_DOUBLE_EQ(j["bounding_box"]["x_min_mm"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(j["bounding_box"]["x_max_mm"].get<double>(), 90.0);
  EXPECT_DOUBLE_EQ(j["bounding_box"]["y_min_mm"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(j["bounding_box"]["y_max_mm"].get<double>(), 35.0);
  const double total = j["estimated_seconds"].get<double>();
  EXPECT_GT(total, 0.0);
  double parts = 0.0;
  for (const auto& [k, v] : j["breakdown_seconds"].items()) parts += v.get<double>();
  EXPECT_NEAR(parts, total, 1e-6 * total);
  EXPECT_TRUE(j["simulated"].get<bool>());
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(CliPlan, TextNamesGridRegionAndEstimate) {
  const auto r = run_cli({"plan", "--config", kFixtures + "/tilted_phantom.toml"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("81 x 26 = 2106 points"));
  EXPECT_THAT(r.out, HasSubstr("x 10 .. 90 mm, y 10 .. 35 mm"));
  EXPECT_THAT(r.out, HasSubstr("estimate"));
}

TEST(CliPlan, BadConfigsExitTwoWithTheKeyAndNothingOnStdout) {
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kFixtures + "/bad_configs")) {
    SCOPED_TRACE(entry.path().filename().string());
    const auto r = run_cli({"plan", "--config", entry.path().string(), "--json"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_THAT(r.err, HasSubstr("palpate: "));
    ++checked;
  }
  EXPECT_GE(checked, 35);
  const auto r = run_cli({"plan", "--config", kFixtures + "/bad_configs/unknown_key.toml"});
  EXPECT_THAT(r.err, HasSubstr("probe.depht_mm: unknown key"));
}

TEST(CliPlan, ARegistrationLatticeOverTheMaximumIsRefusedNamingTheKeyAndTheCount) {
  testing::ScratchDir dir;
  {
    std::ofstream out(dir.file("c.toml"));
    std::string text = testing::read_file(kFixtures + "/paper_phantom.toml");
    text.replace(text.find("strategy = \"raster\""), std::string("strategy = \"raster\"").size(),
                 "strategy = \"continuous\"");
    out << text << "\n[continuous]\nregistration_step_mm = 0.5\n";
  }
  const auto r = run_cli({"plan", "--config", dir.file("c.toml"), "--json"});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_THAT(r.err, HasSubstr("continuous.registration_step_mm: "));
  EXPECT_THAT(r.err, HasSubstr("8211 points (161 x 51), more than the 2500 allowed"));
}

TEST(CliPlan, MissingOrAbsentConfigIsAUsageError) {
  auto r = run_cli({"plan"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--config"));
  EXPECT_TRUE(r.out.empty());
  r = run_cli({"plan", "--config", "/nonexistent/scan.toml"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--config"));
  EXPECT_TRUE(r.out.empty());
}

TEST(CliPlan, HelpExitsZero) {
  for (const char* cmd : {"plan", "scans", "show", "export"}) {
    const auto r = run_cli({cmd, "--help"});
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr("--")) << cmd;
  }
}

}  // namespace
}  // namespace palp::cli

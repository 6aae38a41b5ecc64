// palpate analyze | statics | sense, driven in-process through palp::cli::run.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

struct Result {
  int exit_code = -1;
  std::string out;
  std::string err;
};

Result run_palpate(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"palpate"};
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  Result r;
  r.exit_code = run(static_cast<int>(argv.size()), argv.data(), out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

json run_json(const std::vector<std::string>& args) {
  const Result r = run_palpate(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out);
}

std::string exact(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

void expect_rows_near(const json& actual, const std::vector<std::vector<double>>& expected, double tol) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(actual[i].size(), expected[i].size());
    for (std::size_t j = 0; j < expected[i].size(); ++j) {
      EXPECT_NEAR(actual[i][j].get<double>(), expected[i][j], tol) << "row " << i << " col " << j;
    }
  }
}

TEST(CliCore, AnalyzeReproducesTableIIIThroughTheCli) {
  const json j =
      run_json({"analyze", "--theta-deg", "30", "--delta-deg", "45", "--length-mm", "55", "--json"});
  for (const char* key :
       {"J_x_psi", "singular_values", "U_x", "sensible_screws", "insensible_basis", "V_x"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  expect_rows_near(j["J_x_psi"],
                   {{-14.4304, -18.5690},
                    {14.4304, -18.5690},
                    {17.1741, 0},
                    {-0.7071, 0.6124},
                    {-0.7071, -0.6124},
                    {0, -0.5000}},
                   0.5e-4);
  EXPECT_NEAR(j["singular_values"][0].get<double>(), 26.6912, 0.5e-4);
  EXPECT_NEAR(j["singular_values"][1].get<double>(), 26.2796, 0.5e-4);
  ASSERT_EQ(j["U_x"].size(), 6u);
  const std::vector<double> u1{-.5406, .5406, .6434, -.0265, -.0265, 0};
  const std::vector<double> u2{-.7066, -.7066, .0000, .0233, -.0233, -.0190};
  for (int i = 0; i < 6; ++i) {
    ASSERT_EQ(j["U_x"][i].size(), 6u);
    EXPECT_NEAR(j["U_x"][i][0].get<double>(), u1[i], 0.5e-4);
    EXPECT_NEAR(j["U_x"][i][1].get<double>(), u2[i], 0.5e-4);
  }
  ASSERT_EQ(j["insensible_basis"].size(), 6u);
  EXPECT_EQ(j["insensible_basis"][0].size(), 4u);
  ASSERT_EQ(j["sensible_screws"].size(), 2u);
  for (const json& s : j["sensible_screws"]) {
    EXPECT_TRUE(s.contains("pitch_mm"));
    EXPECT_EQ(s["direction"].size(), 3u);
    EXPECT_EQ(s["point_mm"].size(), 3u);
  }
}

TEST(CliCore, AnalyzeStraightCaseIsRankOne) {
  const json j =
      run_json({"analyze", "--theta-deg", "90", "--delta-deg", "45", "--length-mm", "55", "--json"});
  EXPECT_NEAR(j["singular_values"][0].get<double>(), 27.5182, 0.5e-4);
  EXPECT_EQ(j["singular_values"][1].get<double>(), 0.0);
  EXPECT_EQ(j["rank"].get<int>(), 1);
  EXPECT_EQ(j["sensible_screws"].size(), 1u);
  expect_rows_near(j["J_x_psi"], {{-19.4454, 0}, {19.4454, 0}, {0, 0}, {-0.7071, 0}, {-0.7071, 0}, {0, 0}},
                   0.5e-4);
}

TEST(CliCore, AnalyzeHumanOutputShowsTheMatrices) {
  const Result r = run_palpate({"analyze", "--theta-deg", "30", "--delta-deg", "45", "--length-mm", "55"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("-14.4304"));
  EXPECT_THAT(r.out, HasSubstr("26.6912"));
  EXPECT_THAT(r.out, HasSubstr("Insensible basis"));
}

// statics then sense with the matching prior returns the applied force to 1e-6 g.
void expect_round_trip(const std::vector<double>& force_g, const std::vector<std::string>& prior_args,
                       const std::vector<std::string>& params = {}) {
  std::vector<std::string> statics{"statics",
                                   "--theta-deg",
                                   "45",
                                   "--delta-deg",
                                   "135",
                                   "--json",
                                   "--force-g",
                                   exact(force_g[0]),
                                   exact(force_g[1]),
                                   exact(force_g[2])};
  statics.insert(statics.end(), params.begin(), params.end());
  const json s = run_json(statics);
  ASSERT_TRUE(s.contains("tau_g"));
  ASSERT_EQ(s["tau_g"].size(), 3u);
  std::vector<std::string> sense{"sense", "--theta-deg", "45", "--delta-deg", "135", "--json", "--tau-g"};
  for (const json& t : s["tau_g"]) sense.push_back(exact(t.get<double>()));
  sense.insert(sense.end(), prior_args.begin(), prior_args.end());
  sense.insert(sense.end(), params.begin(), params.end());
  const json w = run_json(sense);
  for (const char* key : {"force_g", "moment_gmm", "residual"}) ASSERT_TRUE(w.contains(key)) << key;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(w["force_g"][i].get<double>(), force_g[i], 1e-6) << "component " << i;
    EXPECT_NEAR(w["moment_gmm"][i].get<double>(), 0.0, 1e-6) << "component " << i;
  }
  EXPECT_LT(std::abs(w["residual"].get<double>()), 1e-6);
}

TEST(CliCore, StaticsThenSenseRoundTripsWithEachPrior) {
  expect_round_trip({34.47, 29.55, 0.0}, {"--prior", "xy-plane"});
  expect_round_trip({34.47, 29.55, 0.0}, {});  // xy-plane is the default
  expect_round_trip({20.0, 0.0, 10.0},
                    {"--prior", "point-friction", "--normal", "0", "0", "1", "--tangent", "1", "0", "0"});
  expect_round_trip({12.0, 0.0, 16.0}, {"--prior", "normal", "--normal", "3", "0", "4"});
  expect_round_trip({25.0, -10.0, 0.0}, {"--prior", "xy-plane"},
                    {"--kappa", "1.169", "--theta-c-deg", "15.21", "--length-mm", "55"});
}

TEST(CliCore, TareCancelsTheBaseline) {
  const json base =
      run_json({"statics", "--theta-deg", "60", "--delta-deg", "0", "--force-g", "0", "0", "0", "--json"});
  const json loaded = run_json(
      {"statics", "--theta-deg", "60", "--delta-deg", "0", "--force-g", "15.37", "-1.02", "0", "--json"});
  std::vector<std::string> sense{"sense", "--theta-deg", "60", "--delta-deg", "0", "--json", "--tau-g"};
  // The loaded reading with a common pretension of 100 g, tared with the same pretension.
  for (const json& t : loaded["tau_g"]) sense.push_back(exact(t.get<double>() + 100.0));
  sense.push_back("--tare-g");
  for (const json& t : base["tau_g"]) sense.push_back(exact(t.get<double>() + 100.0));
  const json w = run_json(sense);
  EXPECT_NEAR(w["force_g"][0].get<double>(), 15.37, 1e-6);
  EXPECT_NEAR(w["force_g"][1].get<double>(), -1.02, 1e-6);
}

TEST(CliCore, StaticsWithMomentChangesTau) {
  const json a =
      run_json({"statics", "--theta-deg", "45", "--delta-deg", "10", "--force-g", "0", "0", "0", "--json"});
  const json b = run_json({"statics", "--theta-deg", "45", "--delta-deg", "10", "--force-g", "0", "0", "0",
                           "--moment-gmm", "100", "0", "0", "--json"});
  EXPECT_GT(std::abs(a["tau_g"][0].get<double>() - b["tau_g"][0].get<double>()), 1e-3);
}

struct BadCase {
  std::vector<std::string> args;
  std::string flag;
};

TEST(CliCore, BadInputExitsTwoNamingTheFlagWithNothingOnStdout) {
  const std::vector<BadCase> cases = {
      {{"analyze", "--theta-deg", "abc", "--delta-deg", "0"}, "--theta-deg"},
      {{"analyze", "--theta-deg", "200", "--delta-deg", "0"}, "--theta-deg"},
      {{"analyze", "--theta-deg", "nan", "--delta-deg", "0"}, "--theta-deg"},
      {{"analyze", "--theta-deg", "30", "--delta-deg", "inf"}, "--delta-deg"},
      {{"analyze", "--theta-deg", "30", "--delta-deg", "0", "--pitch-radius-mm", "40"},
       "--pitch-radius-mm 40"},
      {{"analyze", "--delta-deg", "0"}, "--theta-deg"},
      {{"analyze", "--theta-deg", "30", "--delta-deg", "0", "--length-mm", "-5"}, "--length-mm -5"},
      {{"analyze", "--theta-deg", "30", "--delta-deg", "0", "--inner-diameter-mm", "1.0"},
       "--inner-diameter-mm 1"},
      {{"analyze", "--theta-deg", "30", "--delta-deg", "0", "--primary-inner-diameter-mm", "2"},
       "--primary-inner-diameter-mm 2"},
      {{"analyze", "--theta-deg", "30", "--delta-deg", "0", "--kappa", "zero"}, "--kappa"},
      {{"statics", "--theta-deg", "30", "--delta-deg", "0", "--force-g", "1", "2"}, "--force-g"},
      {{"statics", "--theta-deg", "30", "--delta-deg", "0", "--force-g", "1", "x", "3"}, "--force-g"},
      {{"sense", "--theta-deg", "30", "--delta-deg", "0", "--tau-g", "1", "2", "3", "--prior", "normal"},
       "--normal"},
      {{"sense", "--theta-deg", "30", "--delta-deg", "0", "--tau-g", "1", "2", "3", "--prior", "sideways"},
       "--prior"},
      {{"sense", "--theta-deg", "30", "--delta-deg", "0", "--tau-g", "1", "2", "3", "--prior",
        "point-friction", "--normal", "0", "0", "1", "--tangent", "0", "1", "1"},
       "--tangent"},
      {{"sense", "--theta-deg", "30", "--delta-deg", "0", "--tau-g", "1", "2", "3", "--tare-g", "1"},
       "--tare-g"},
  };
  for (const BadCase& c : cases) {
    const Result r = run_palpate(c.args);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, kExitUsage) << joined << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << joined << "\nstdout: " << r.out;
    EXPECT_THAT(r.err, HasSubstr(c.flag)) << joined << "\nstderr: " << r.err;
  }
}

TEST(CliCore, EverySubcommandHasHelp) {
  for (const char* sub : {"analyze", "statics", "sense"}) {
    const Result r = run_palpate({sub, "--help"});
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_THAT(r.out, HasSubstr("--length-mm")) << sub << ": " << r.out;
    EXPECT_THAT(r.out, HasSubstr("--theta-deg")) << sub;
  }
}

}  // namespace
}  // namespace palp::cli

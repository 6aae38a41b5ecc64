// The bounds of the scan configuration that are not a single bad file each (those are in
// fixtures/bad_configs): what a message says about a range and about a key with a control
// character in it, and which continuous speed a config gets when it names none.

#include <cstring>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/config/key_list.hpp"
#include "palp/core/config_error.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kRegion = "[region]\norigin_mm = [10, 10]\nsize_mm = [20, 10]\nsafe_z_mm = 20\n";

// Real devices with a stage of 500 mm/min in X: its rate caps the sliding speed.
constexpr const char* kSlowStage = R"([devices]
stage = "tcp://127.0.0.1:5023"
actuators = "tcp://127.0.0.1:5024"
loadcells = "tcp://127.0.0.1:5025"
[stage]
min_mm = [0, 0, 0]
max_mm = [100, 50, 40]
max_rate_mm_per_min = [500, 800, 800]
[loadcells]
gain_g_per_count = [1, 1, 1]
offset_counts = [0, 0, 0]
[geometry]
stage_rpy_deg = [0, -90, 0]
stage_origin_mm = [50, -40, -47]
)";

core::ConfigError config_error(const std::string& text) {
  try {
    parse_scan_config(text, "test.toml");
  } catch (const core::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "expected ConfigError for:\n" << text;
  return core::ConfigError("", "");
}

TEST(ConfigBounds, AOneSidedRangeSaysWhichSideWasBroken) {
  const config::Range positive = config::Range::positive();
  EXPECT_EQ(positive.refusal(-1.0), "must be above 0, got -1");
  EXPECT_EQ(positive.refusal(1e308), "must be at most 1e+300, got 1e+308");
  EXPECT_EQ(config::Range::non_negative().refusal(-2.0), "must be at least 0, got -2");
  EXPECT_EQ(config::Range::any().refusal(-1e308), "must be at least -1e+300, got -1e+308");
  // Both bounds real: the interval, as the README shows it.
  EXPECT_EQ((config::Range{0.0, 5.0, true, false}).refusal(7.0), "must be in (0, 5], got 7");
}

TEST(ConfigBounds, NoMessageCallsABoundInfinite) {
  const auto e = config_error(std::string(kRegion) + "[probe]\nsettle_s = 1e308\n");
  EXPECT_EQ(e.key(), "probe.settle_s");
  EXPECT_THAT(e.reason(), Not(HasSubstr("inf")));
  const auto size = config_error("[region]\norigin_mm = [10, 10]\nsize_mm = [1e308, 10]\nsafe_z_mm = 20\n");
  EXPECT_EQ(size.key(), "region.size_mm[0]");
  EXPECT_EQ(size.reason(), "must be in [0, 200000], got 1e+308");
}

TEST(ConfigBounds, ANulInAKeyIsShownEscapedAndTheMessageIsWhole) {
  const auto e = config_error(std::string(kRegion) + "[probe]\n\"de\\u0000pth\" = 1\n");
  EXPECT_EQ(e.key(), "probe.de\\x00pth");
  const std::string what = e.what();
  EXPECT_EQ(std::strlen(e.what()), what.size()) << "a NUL ends the C string";
  EXPECT_EQ(what, "probe.de\\x00pth: unknown key");
}

TEST(ConfigBounds, ControlCharactersInAValueAreShownEscaped) {
  const auto e = config_error(std::string(kRegion) + "[tare]\npolicy = \"once\\u001b[2J\"\n");
  EXPECT_EQ(e.key(), "tare.policy");
  EXPECT_THAT(e.reason(), HasSubstr("got \"once\\x1b[2J\""));
  EXPECT_THAT(std::string(e.what()), Not(HasSubstr("\x1b")));
}

TEST(ConfigBounds, TheDefaultSlidingSpeedIsCappedAtTheStagesRateAndAGivenOneIsNot) {
  const ScanConfig slow = parse_scan_config(std::string(kRegion) + kSlowStage, "slow.toml");
  EXPECT_DOUBLE_EQ(slow.continuous.speed_mm_per_s, 500.0 / 60.0);
  const auto e = config_error(std::string(kRegion) + kSlowStage + "[continuous]\nspeed_mm_per_s = 9\n");
  EXPECT_EQ(e.key(), "continuous.speed_mm_per_s");
  EXPECT_THAT(e.reason(), HasSubstr("the stage's X/Y max rate (500 mm/min"));
  // At the floor of GRBL's feed (1 mm/min) it is taken; below it, refused.
  const ScanConfig floor =
      parse_scan_config(std::string(kRegion) + "[continuous]\nspeed_mm_per_s = 0.0166667\n", "floor.toml");
  EXPECT_NEAR(floor.continuous.speed_mm_per_s * 60.0, 1.0, 1e-4);
  EXPECT_EQ(config_error(std::string(kRegion) + "[continuous]\nspeed_mm_per_s = 0.001\n").key(),
            "continuous.speed_mm_per_s");
}

TEST(ConfigBounds, RobotDimensionsHavePhysicalRanges) {
  for (const char* line : {"length_mm = 1e300", "pitch_radius_mm = 1e9", "outer_diameter_primary_mm = 500",
                           "youngs_modulus_primary_gpa = 62e9", "kappa = 1e300"}) {
    SCOPED_TRACE(line);
    const auto e = config_error(std::string(kRegion) + "[robot]\n" + line + "\n");
    EXPECT_EQ(e.key().rfind("robot.", 0), 0u) << e.what();
    EXPECT_THAT(e.reason(), HasSubstr("must be in"));
  }
}

TEST(ConfigBounds, ProbeForcesHaveAnUpperBound) {
  const auto e = config_error(std::string(kRegion) + "[probe]\nsafety_force_limit_g = 1e300\n");
  EXPECT_EQ(e.key(), "probe.safety_force_limit_g");
  EXPECT_EQ(e.reason(), "must be in (0, 10000], got 1e+300");
}

}  // namespace
}  // namespace palp::scan

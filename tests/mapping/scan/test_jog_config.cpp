// probe.jog_force_limit_g: its default below the scan's safety limit, and its bounds.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/guarded_jog.hpp"

namespace palp::scan {
namespace {

using ::testing::HasSubstr;

std::string with_probe(const std::string& probe_lines) {
  return "[region]\norigin_mm = [10, 10]\nsize_mm = [20, 10]\nsafe_z_mm = 20\n[probe]\n" + probe_lines;
}

TEST(SecJogConfig, TheJogForceLimitDefaultsBelowTheSafetyLimit) {
  EXPECT_DOUBLE_EQ(parse_scan_config(with_probe(""), "t").probe.jog_force_limit_g, 100.0);  // safety 500
  EXPECT_DOUBLE_EQ(parse_scan_config(with_probe("safety_force_limit_g = 120\n"), "t").probe.jog_force_limit_g,
                   60.0);
  EXPECT_DOUBLE_EQ(parse_scan_config(with_probe("jog_force_limit_g = 250\n"), "t").probe.jog_force_limit_g,
                   250.0);
}

TEST(SecJogConfig, AJogForceLimitAboveTheSafetyLimitOrNotPositiveIsRefused) {
  for (const std::string line :
       {"jog_force_limit_g = 501\n", "jog_force_limit_g = 0\n", "jog_force_limit_g = -5\n",
        "jog_force_limit_g = nan\n", "jog_force_limit_g = inf\n"}) {
    try {
      parse_scan_config(with_probe(line), "t");
      ADD_FAILURE() << "accepted " << line;
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.key(), "probe.jog_force_limit_g") << line;
    }
  }
  try {
    parse_scan_config(with_probe("safety_force_limit_g = 80\njog_force_limit_g = 90\n"), "t");
    ADD_FAILURE() << "a jog limit above the safety limit was accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("probe.jog_force_limit_g"));
    EXPECT_THAT(e.what(), HasSubstr("probe.safety_force_limit_g (80 g)"));
    EXPECT_THAT(e.what(), HasSubstr("got 90"));
  }
}

// Straight (theta_L = 90 deg) the robot cannot sense a push along its axis; sideways it can.
TEST(SecJogConfig, AJogSensesTheForceExceptAlongTheAxisOfTheStraightRobot) {
  const std::string text = with_probe("") + "[robot.configuration]\ntheta_deg = 60\ndelta_deg = 0\n";
  const ScanConfig axial = parse_scan_config(text + "[geometry]\ncontact_normal = [0, 0, 1]\n", "t");
  const ScanConfig sideways = parse_scan_config(text + "[geometry]\ncontact_normal = [-1, 0, 0]\n", "t");
  const auto psi = [](double theta_deg) { return core::Configuration{core::deg_to_rad(theta_deg), 0.0}; };
  EXPECT_FALSE(jog_force_sensible_at(axial, psi(90)));
  EXPECT_FALSE(jog_force_sensible_at(axial, psi(89.5)));
  EXPECT_TRUE(jog_force_sensible_at(axial, psi(60)));
  EXPECT_TRUE(jog_force_sensible_at(axial, psi(80)));
  EXPECT_TRUE(jog_force_sensible_at(sideways, psi(90)));
}

}  // namespace
}  // namespace palp::scan

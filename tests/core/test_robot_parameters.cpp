#include "palp/core/robot_parameters.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "palp/core/config_error.hpp"

namespace palp::core {
namespace {

using ::testing::HasSubstr;

struct BadField {
  std::string key;
  std::function<void(RobotParameters&)> spoil;
  std::string value_text;
};

TEST(RobotParameters, TableIIDefaultsAreValid) {
  const RobotParameters p = table_ii_parameters();
  EXPECT_NO_THROW(p.validate());
  EXPECT_DOUBLE_EQ(p.length_m, 0.050);
  EXPECT_DOUBLE_EQ(p.pitch_radius_m, 0.003);
  EXPECT_DOUBLE_EQ(p.kappa, 1.0);
  EXPECT_DOUBLE_EQ(p.theta_c_rad, 0.0);
}

TEST(RobotParameters, ValidationNamesTheFieldAndValue) {
  const std::vector<BadField> cases = {
      {"length_m", [](RobotParameters& p) { p.length_m = -0.01; }, "-0.01"},
      {"pitch_radius_m", [](RobotParameters& p) { p.pitch_radius_m = 0.0; }, "0"},
      {"pitch_radius_m", [](RobotParameters& p) { p.pitch_radius_m = 0.04; }, "0.04"},
      {"division_angle_rad", [](RobotParameters& p) { p.division_angle_rad = 0.0; }, "0"},
      {"youngs_modulus_secondary_pa", [](RobotParameters& p) { p.youngs_modulus_secondary_pa = -1.0; }, "-1"},
      {"inner_diameter_primary_m", [](RobotParameters& p) { p.inner_diameter_primary_m = 0.001; }, "0.001"},
      {"outer_diameter_secondary_m", [](RobotParameters& p) { p.outer_diameter_secondary_m = std::nan(""); },
       "nan"},
      {"kappa", [](RobotParameters& p) { p.kappa = 0.0; }, "0"},
      {"theta_c_rad", [](RobotParameters& p) { p.theta_c_rad = 2.0; }, "2"},
      {"theta_L_min_rad", [](RobotParameters& p) { p.theta_L_min_rad = -0.1; }, "-0.1"},
  };
  for (const BadField& c : cases) {
    RobotParameters p = table_ii_parameters();
    c.spoil(p);
    try {
      p.validate();
      ADD_FAILURE() << c.key << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), c.key);
      EXPECT_THAT(std::string(e.what()), HasSubstr(c.value_text)) << e.what();
    }
  }
}

}  // namespace
}  // namespace palp::core

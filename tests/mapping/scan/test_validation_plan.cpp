// The validation plan: the paper's Table IV by default, strict TOML otherwise.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "palp/core/config_error.hpp"
#include "palp/mapping/scan/validation_plan.hpp"

namespace palp::scan {
namespace {

using ::testing::HasSubstr;

TEST(ValidationPlan, TheDefaultIsTableIv) {
  const procedures::ValidationPlan p = procedures::table_iv_plan();
  ASSERT_EQ(p.configurations.size(), 3u);
  EXPECT_EQ(p.configurations[0].theta_deg, 60.0);
  EXPECT_EQ(p.configurations[0].delta_deg, 0.0);
  EXPECT_EQ(p.configurations[0].direction_deg, -3.8);
  EXPECT_EQ(p.configurations[1].theta_deg, 30.0);
  EXPECT_EQ(p.configurations[1].delta_deg, -90.0);
  EXPECT_EQ(p.configurations[1].direction_deg, -31.2);
  EXPECT_EQ(p.configurations[2].theta_deg, 45.0);
  EXPECT_EQ(p.configurations[2].delta_deg, 135.0);
  EXPECT_EQ(p.configurations[2].direction_deg, 40.6);
  for (const auto& c : p.configurations) {
    ASSERT_EQ(c.loads_g.size(), 6u);
    for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(c.loads_g[i], 5.4 + 10.0 * static_cast<double>(i), 1e-12);
  }
  EXPECT_EQ(p.repeats, 3);
  EXPECT_EQ(p.loads(), 18);
}

TEST(ValidationPlan, ReadsAPlanWithDefaultsAndPerConfigurationLoads) {
  const procedures::ValidationPlan p = procedures::parse_validation_plan(R"(
repeats = 2
readings = 8
settle_s = 0.1
loads_g = [10, 20]
[[configurations]]
theta_deg = 50
delta_deg = 30
direction_deg = 12
[[configurations]]
theta_deg = 120
delta_deg = -45
direction_deg = -170
loads_g = [7.5]
)",
                                                                         "plan.toml");
  EXPECT_EQ(p.repeats, 2);
  EXPECT_EQ(p.readings, 8);
  EXPECT_EQ(p.tare_readings, 32);
  EXPECT_DOUBLE_EQ(p.settle_s, 0.1);
  ASSERT_EQ(p.configurations.size(), 2u);
  EXPECT_EQ(p.configurations[0].loads_g, (std::vector<double>{10, 20}));
  EXPECT_EQ(p.configurations[1].loads_g, (std::vector<double>{7.5}));
  EXPECT_EQ(p.configurations[1].theta_deg, 120.0);
  EXPECT_EQ(p.loads(), 3);
  EXPECT_THAT(p.text, HasSubstr("repeats = 2"));
}

std::string key_of(const std::string& text) {
  try {
    (void)procedures::parse_validation_plan(text, "plan.toml");
  } catch (const core::ConfigError& e) {
    return e.key();
  }
  return "<accepted>";
}

TEST(ValidationPlan, ErrorsNameTheDottedKey) {
  const std::string one = "[[configurations]]\ntheta_deg = 60\ndelta_deg = 0\ndirection_deg = 0\n";
  EXPECT_EQ(key_of(one), "<accepted>");
  EXPECT_EQ(key_of("repeats = 3\n"), "configurations");
  EXPECT_EQ(key_of("configurations = 3\n"), "configurations");
  EXPECT_EQ(key_of("repeat = 3\n" + one), "repeat");
  EXPECT_EQ(key_of("repeats = 0\n" + one), "repeats");
  EXPECT_EQ(key_of("readings = 2.5\n" + one), "readings");
  EXPECT_EQ(key_of("settle_s = -1\n" + one), "settle_s");
  EXPECT_EQ(key_of("loads_g = []\n" + one), "loads_g");
  EXPECT_EQ(key_of("loads_g = [5, -1]\n" + one), "loads_g[1]");
  EXPECT_EQ(key_of("loads_g = [5, \"x\"]\n" + one), "loads_g[1]");
  EXPECT_EQ(key_of(one + "[[configurations]]\ntheta_deg = 89\ndelta_deg = 0\ndirection_deg = 0\n"),
            "configurations[1].theta_deg");
  EXPECT_EQ(key_of("[[configurations]]\ntheta_deg = 60\ndirection_deg = 0\n"), "configurations[0].delta_deg");
  EXPECT_EQ(key_of("[[configurations]]\ntheta_deg = 200\ndelta_deg = 0\ndirection_deg = 0\n"),
            "configurations[0].theta_deg");
  EXPECT_EQ(key_of(one + "mass = 3\n"), "configurations[0].mass");
  EXPECT_EQ(key_of(one + "loads_g = [3000]\n"), "configurations[0].loads_g[0]");
  EXPECT_EQ(key_of("repeats = \n").rfind("plan.toml:1:", 0), 0u) << key_of("repeats = \n");
}

TEST(ValidationPlan, AMissingFileIsNamed) {
  try {
    (void)procedures::load_validation_plan("/nonexistent/plan.toml");
    FAIL() << "accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key(), "/nonexistent/plan.toml");
  }
}

}  // namespace
}  // namespace palp::scan

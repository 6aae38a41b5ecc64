// Eq. (32) by least squares, its plausibility warnings, and theta_L read from an end disk.

#include <cmath>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/core/kinematic_calibration.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"

namespace palp::core {
namespace {

using ::testing::HasSubstr;

// Actual angles of a robot with (kappa, theta_c) commanded nominally: Eq. (32) solved.
std::vector<double> actual_of(const std::vector<double>& desired, double kappa, double theta_c) {
  std::vector<double> out;
  out.reserve(desired.size());
  for (double d : desired) out.push_back((d + theta_c) / kappa);
  return out;
}

std::vector<double> desired_sweep() {
  std::vector<double> d;
  for (int deg = 90; deg >= 0; deg -= 10) d.push_back(deg_to_rad(deg));
  return d;
}

TEST(KinematicCalibration, RecoversThePapersValuesFromExactAngles) {
  const auto desired = desired_sweep();
  const auto fit = fit_kinematic_calibration(desired, actual_of(desired, 1.169, deg_to_rad(15.21)));
  EXPECT_NEAR(fit.kappa, 1.169, 1e-12);
  EXPECT_NEAR(rad_to_deg(fit.theta_c_rad), 15.21, 1e-10);
  EXPECT_NEAR(fit.rms_rad, 0.0, 1e-12);
  EXPECT_NEAR(fit.r_squared, 1.0, 1e-12);
  EXPECT_EQ(fit.points, 10);
  EXPECT_TRUE(kinematic_fit_warnings(fit).empty());
}

TEST(KinematicCalibration, NoisyAnglesGiveTheirRmsAndStayClose) {
  const auto desired = desired_sweep();
  auto actual = actual_of(desired, 1.169, deg_to_rad(15.21));
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, deg_to_rad(0.2));
  std::vector<double> d3, a3;
  for (int rep = 0; rep < 3; ++rep) {
    for (std::size_t i = 0; i < desired.size(); ++i) {
      d3.push_back(desired[i]);
      a3.push_back(actual[i] + noise(rng));
    }
  }
  const auto fit = fit_kinematic_calibration(d3, a3);
  EXPECT_NEAR(fit.kappa, 1.169, 0.01);
  EXPECT_NEAR(rad_to_deg(fit.theta_c_rad), 15.21, 0.3);
  EXPECT_NEAR(rad_to_deg(fit.rms_rad), 0.2, 0.08);
  EXPECT_GT(fit.r_squared, 0.999);
}

TEST(KinematicCalibration, WarnsAboutPoorOrImplausibleFits) {
  const auto desired = desired_sweep();
  const auto far = fit_kinematic_calibration(desired, actual_of(desired, 2.0, deg_to_rad(45.0)));
  const auto warnings = kinematic_fit_warnings(far);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_THAT(warnings[0], HasSubstr("kappa"));
  EXPECT_THAT(warnings[1], HasSubstr("theta_c"));
  auto scattered = actual_of(desired, 1.0, 0.0);
  for (std::size_t i = 0; i < scattered.size(); i += 2) scattered[i] += deg_to_rad(8.0);
  const auto poor = kinematic_fit_warnings(fit_kinematic_calibration(desired, scattered));
  ASSERT_FALSE(poor.empty());
  EXPECT_THAT(poor[0], HasSubstr("poor fit"));
}

TEST(KinematicCalibration, RefusesWhatCannotBeFitted) {
  EXPECT_THROW(fit_kinematic_calibration({1.0, 0.5}, {1.0, 0.5}), std::invalid_argument);
  EXPECT_THROW(fit_kinematic_calibration({1.0, 0.5, 0.2}, {1.0, 0.5}), std::invalid_argument);
  EXPECT_THROW(fit_kinematic_calibration({1.0, 1.0, 1.0}, {1.0, 1.1, 0.9}), std::invalid_argument);
  EXPECT_THROW(fit_kinematic_calibration({1.0, 0.5, NAN}, {1.0, 0.5, 0.2}), std::invalid_argument);
}

TEST(KinematicCalibration, ThetaLFromTheEndDiskInvertsTheTipPose) {
  const RobotParameters params = table_ii_parameters();
  for (double theta_deg : {90.0, 75.0, 40.0, 10.0, 0.0}) {
    for (double delta_deg : {0.0, 120.0, -60.0, 200.0}) {
      const Configuration psi{deg_to_rad(theta_deg), deg_to_rad(delta_deg)};
      EXPECT_NEAR(rad_to_deg(theta_L_from_end_disk(tip_pose(params, psi).R_BE)), theta_deg, 1e-9)
          << theta_deg << " " << delta_deg;
    }
  }
}

}  // namespace
}  // namespace palp::core

#include "palp/core/kinematics.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "core_test_helpers.hpp"
#include "eigen_testing.hpp"
#include "palp/core/screw_metric.hpp"

namespace palp::core {
namespace {

using testing::calibrated_parameters;
using ::testing::HasSubstr;
using testing::nominal_and_calibrated;
using testing::random_bent_configuration;
using testing::table_iii_parameters;

Vector3 vee(const Matrix3& S) { return {S(2, 1), S(0, 2), S(1, 0)}; }

// The straight limit, Eq. (7), written out independently.
Matrix62 straight_limit(double L, double delta) {
  Matrix62 J = Matrix62::Zero();
  J.col(0) << -(L / 2) * std::cos(delta), (L / 2) * std::sin(delta), 0, -std::sin(delta), -std::cos(delta), 0;
  return J;
}

TEST(Kinematics, TableIIIJacobianCaseStudy2) {
  const Matrix62 J_mm = twist_jacobian_to_screw_units(
      twist_jacobian(table_iii_parameters(), {deg_to_rad(30.0), deg_to_rad(45.0)}));
  Matrix62 expected;
  expected << -14.4304, -18.5690, 14.4304, -18.5690, 17.1741, 0, -0.7071, 0.6124, -0.7071, -0.6124, 0,
      -0.5000;
  EXPECT_MATRIX_NEAR(J_mm, expected, 0.5e-4);
}

TEST(Kinematics, TableIIIJacobianStraightCaseStudy1) {
  const Matrix62 J_mm =
      twist_jacobian_to_screw_units(twist_jacobian(table_iii_parameters(), {kTheta0, deg_to_rad(45.0)}));
  Matrix62 expected = Matrix62::Zero();
  expected.col(0) << -19.4454, 19.4454, 0, -0.7071, -0.7071, 0;
  EXPECT_MATRIX_NEAR(J_mm, expected, 0.5e-4);
}

TEST(Kinematics, JacobianIsContinuousAtStraightFromAnyDelta) {
  const RobotParameters p = table_ii_parameters();
  for (int k = 0; k < 24; ++k) {
    const double delta = -std::numbers::pi + k * std::numbers::pi / 12.0 + 0.01;
    const Matrix62 limit = straight_limit(p.length_m, delta);
    EXPECT_MATRIX_NEAR(twist_jacobian(p, {kTheta0, delta}), limit, 1e-15);
    for (double eps : {1e-12, -1e-12, 1e-9, -1e-9, 1e-7, -1e-7}) {
      const Matrix62 J = twist_jacobian(p, {kTheta0 + eps, delta});
      EXPECT_TRUE(J.allFinite());
      // Lipschitz in eps (the derivative is bounded by about L), so within 1e-9 for |eps| <= 1e-9.
      EXPECT_MATRIX_NEAR(J, limit, std::max(1e-15, 1.5 * std::abs(eps)));
    }
  }
}

TEST(Kinematics, JacobianHasNoSeamWhereTheSeriesHandsOver) {
  // The series is used for |eps| < 0.05; the closed form beyond must agree at the seam.
  const RobotParameters p = table_ii_parameters();
  for (double side : {1.0, -1.0}) {
    const double seam = kTheta0 + side * 0.05;
    const Matrix62 inside = twist_jacobian(p, {seam - side * 1e-13, 0.3});
    const Matrix62 outside = twist_jacobian(p, {seam + side * 1e-13, 0.3});
    EXPECT_MATRIX_NEAR(inside, outside, 1e-12);
  }
}

// Central differences of the pose against J_x_psi: linear rows vs d p / d psi, angular
// rows vs the angular velocity of R_BG, [omega]x = dR/dpsi R^T.
void expect_jacobian_matches_pose(const RobotParameters& p, const Configuration& psi) {
  constexpr double h = 1e-6;
  const Matrix62 J = twist_jacobian(p, psi);
  const Matrix3 R = tip_pose(p, psi).R_BG;
  Matrix62 fd;
  for (int j = 0; j < 2; ++j) {
    Vector2 plus = psi.as_vector(), minus = psi.as_vector();
    plus(j) += h;
    minus(j) -= h;
    const TipPose tp = tip_pose(p, Configuration::from_vector(plus));
    const TipPose tm = tip_pose(p, Configuration::from_vector(minus));
    fd.block<3, 1>(0, j) = (tp.p_BT_B - tm.p_BT_B) / (2 * h);
    const Matrix3 dR = (tp.R_BG - tm.R_BG) / (2 * h);
    fd.block<3, 1>(3, j) = vee(dR * R.transpose());
  }
  EXPECT_MATRIX_NEAR(J.topRows<3>(), fd.topRows<3>(), 1e-9)
      << "theta_L " << psi.theta_L_rad << " delta " << psi.delta_rad;
  EXPECT_MATRIX_NEAR(J.bottomRows<3>(), fd.bottomRows<3>(), 1e-8)
      << "theta_L " << psi.theta_L_rad << " delta " << psi.delta_rad;
}

TEST(Kinematics, TwistJacobianMatchesFiniteDifferencesOfThePose) {
  std::mt19937 rng(7);
  for (int k = 0; k < 50; ++k)
    expect_jacobian_matches_pose(table_ii_parameters(), random_bent_configuration(rng));
  // Near and at straight (the series), across the seam, and bent past straight.
  for (double theta :
       {kTheta0, kTheta0 + 1e-4, kTheta0 - 0.049, kTheta0 - 0.051, kTheta0 + 0.7, 0.0 + 1e-3}) {
    expect_jacobian_matches_pose(table_ii_parameters(), {theta, 1.1});
  }
}

TEST(Kinematics, TipPoseIsTheCircularArc) {
  const RobotParameters p = table_ii_parameters();
  // Straight: the tip is L above the base, frames aligned.
  const TipPose straight = tip_pose(p, {kTheta0, 0.7});
  EXPECT_MATRIX_NEAR(straight.p_BT_B, Vector3(0, 0, p.length_m), 1e-15);
  EXPECT_MATRIX_NEAR(straight.R_BG, Matrix3::Identity(), 1e-15);
  // Bent by 90 deg towards +x (delta = 0): a quarter circle of radius 2L/pi.
  const TipPose quarter = tip_pose(p, {0.0, 0.0});
  const double rho = p.length_m / kTheta0;
  EXPECT_MATRIX_NEAR(quarter.p_BT_B, Vector3(rho, 0, rho), 1e-15);
  EXPECT_MATRIX_NEAR(Vector3(quarter.R_BE.col(2)), Vector3(1, 0, 0), 1e-15);  // tangent along +x
}

TEST(Kinematics, JointJacobianMatchesFiniteDifferencesOfJointPositions) {
  constexpr double h = 1e-6;
  std::mt19937 rng(11);
  for (const RobotParameters& p : nominal_and_calibrated()) {
    for (int k = 0; k < 30; ++k) {
      const Configuration psi = random_bent_configuration(rng);
      Matrix32 fd;
      for (int j = 0; j < 2; ++j) {
        Vector2 plus = psi.as_vector(), minus = psi.as_vector();
        plus(j) += h;
        minus(j) -= h;
        fd.col(j) = (joint_positions(p, Configuration::from_vector(plus)) -
                     joint_positions(p, Configuration::from_vector(minus))) /
                    (2 * h);
      }
      EXPECT_MATRIX_NEAR(joint_jacobian(p, psi), fd, 1e-10);
    }
  }
}

TEST(Kinematics, JointPositionsFollowEquationOne) {
  const RobotParameters p = table_ii_parameters();
  const Configuration psi{deg_to_rad(30.0), deg_to_rad(20.0)};
  const Vector3 q = joint_positions(p, psi);
  for (int i = 0; i < 3; ++i) {
    const double delta_i = psi.delta_rad + i * p.division_angle_rad;
    EXPECT_NEAR(q(i), p.pitch_radius_m * std::cos(delta_i) * (psi.theta_L_rad - kTheta0), 1e-15);
  }
  EXPECT_MATRIX_NEAR(backbone_lengths(p, psi), (Vector3::Constant(p.length_m) + q).eval(), 1e-15);
  // Calibrated (33): the commanded angle is kappa theta_L - theta_c.
  const RobotParameters c = calibrated_parameters();
  const Vector3 qc = joint_positions(c, psi);
  EXPECT_NEAR(
      qc(0),
      c.pitch_radius_m * std::cos(psi.delta_rad) * (c.kappa * psi.theta_L_rad - c.theta_c_rad - kTheta0),
      1e-15);
}

TEST(Kinematics, DirectKinematicsInvertsInverseKinematics) {
  std::mt19937 rng(3);
  for (const RobotParameters& p : nominal_and_calibrated()) {
    for (int k = 0; k < 200; ++k) {
      Configuration psi = random_bent_configuration(rng);
      if (k < 3) psi.delta_rad = std::numbers::pi / 2 - k * p.division_angle_rad;  // one Delta_i = 0
      const Configuration back = configuration_from_joints(p, joint_positions(p, psi));
      EXPECT_NEAR(back.theta_L_rad, psi.theta_L_rad, 1e-10);
      EXPECT_NEAR(testing::wrap_angle(back.delta_rad - psi.delta_rad), 0.0, 1e-10);
    }
  }
}

TEST(Kinematics, DirectKinematicsIgnoresCommonModeAndHandlesStraight) {
  const RobotParameters p = table_ii_parameters();
  const Configuration psi{deg_to_rad(40.0), deg_to_rad(-70.0)};
  const Configuration back = configuration_from_joints(p, joint_positions(p, psi) + Vector3::Constant(1e-3));
  EXPECT_NEAR(back.theta_L_rad, psi.theta_L_rad, 1e-12);
  EXPECT_NEAR(back.delta_rad, psi.delta_rad, 1e-12);
  const Configuration straight = configuration_from_joints(p, Vector3::Zero());
  EXPECT_DOUBLE_EQ(straight.theta_L_rad, kTheta0);
  EXPECT_DOUBLE_EQ(straight.delta_rad, 0.0);
  // The other branch (theta_L > theta_0) maps to the bending side with delta + pi.
  const Configuration mirrored = configuration_from_joints(p, joint_positions(p, {kTheta0 + 0.5, 0.2}));
  EXPECT_NEAR(mirrored.theta_L_rad, kTheta0 - 0.5, 1e-12);
  EXPECT_NEAR(testing::wrap_angle(mirrored.delta_rad - (0.2 + std::numbers::pi)), 0.0, 1e-12);
}

TEST(Kinematics, RejectsConfigurationsOutOfRange) {
  const RobotParameters p = table_ii_parameters();
  for (const Configuration bad : {Configuration{-0.1, 0.0}, Configuration{std::numbers::pi + 0.01, 0.0},
                                  Configuration{std::nan(""), 0.0}, Configuration{1.0, INFINITY}}) {
    EXPECT_THROW(twist_jacobian(p, bad), std::invalid_argument);
    EXPECT_THROW(tip_pose(p, bad), std::invalid_argument);
    EXPECT_THROW(joint_positions(p, bad), std::invalid_argument);
  }
  try {
    joint_jacobian(p, {-0.5, 0.0});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("theta_L_rad")) << e.what();
    EXPECT_THAT(std::string(e.what()), HasSubstr("-0.5")) << e.what();
  }
  EXPECT_THROW(configuration_from_joints(p, Vector3(0, std::nan(""), 0)), std::invalid_argument);
}

}  // namespace
}  // namespace palp::core

#include "palp/core/statics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core_test_helpers.hpp"
#include "eigen_testing.hpp"
#include "palp/core/kinematics.hpp"

namespace palp::core {
namespace {

using testing::calibrated_parameters;
using testing::nominal_and_calibrated;
using testing::random_bent_configuration;

Vector2 energy_gradient_by_finite_differences(const RobotParameters& p, const Configuration& psi) {
  constexpr double h = 1e-6;
  Vector2 fd;
  for (int j = 0; j < 2; ++j) {
    Vector2 plus = psi.as_vector(), minus = psi.as_vector();
    plus(j) += h;
    minus(j) -= h;
    fd(j) = (elastic_energy(p, Configuration::from_vector(plus)) -
             elastic_energy(p, Configuration::from_vector(minus))) /
            (2 * h);
  }
  return fd;
}

TEST(Statics, EnergyGradientMatchesFiniteDifferencesNominalAndCalibrated) {
  std::mt19937 rng(5);
  for (const RobotParameters& p : nominal_and_calibrated()) {
    for (int k = 0; k < 50; ++k) {
      const Configuration psi = random_bent_configuration(rng);
      const Vector2 grad = elastic_energy_gradient(p, psi);
      const Vector2 fd = energy_gradient_by_finite_differences(p, psi);
      EXPECT_MATRIX_NEAR(grad, fd, 1e-9) << "kappa " << p.kappa;
    }
  }
}

TEST(Statics, NominalGradientIsThePrintedEquation14) {
  // With kappa = 1, theta_c = 0 the corrected (35) collapses to the printed form after (14).
  const RobotParameters p = table_ii_parameters();
  const Configuration psi{deg_to_rad(35.0), deg_to_rad(10.0)};
  const double eps = psi.theta_L_rad - kTheta0;
  const Vector3 L_i = backbone_lengths(p, psi);
  const Vector3 delta_i = backbone_angles(p, psi.delta_rad);
  const double EIp = p.bending_stiffness_primary_nm2(), EIs = p.bending_stiffness_secondary_nm2();
  double sum_inv = 0, sum_cos = 0, sum_sin = 0;
  for (int i = 0; i < 3; ++i) {
    sum_inv += EIs / L_i(i);
    sum_cos += std::cos(delta_i(i)) / (L_i(i) * L_i(i));
    sum_sin += std::sin(delta_i(i)) / (L_i(i) * L_i(i));
  }
  const Vector2 printed(eps * (EIp / p.length_m + sum_inv) - eps * eps / 2 * EIs * p.pitch_radius_m * sum_cos,
                        eps * eps * eps / 2 * EIs * p.pitch_radius_m * sum_sin);
  EXPECT_MATRIX_NEAR(elastic_energy_gradient(p, psi), printed, 1e-12);
}

TEST(Statics, BendingStiffnessIsTableII) {
  const RobotParameters p = table_ii_parameters();
  // I = pi/64 (0.889^4 - 0.762^4) mm^4 = 0.014110 mm^4; E I = 874.8 N mm^2.
  EXPECT_NEAR(p.bending_stiffness_secondary_nm2() * 1e6, 874.8, 0.1);
  EXPECT_NEAR(p.bending_stiffness_primary_nm2() * 1e6, 874.8, 0.1);
}

TEST(Statics, EnergyVanishesWhenStraight) {
  EXPECT_EQ(elastic_energy(table_ii_parameters(), {kTheta0, 0.4}), 0.0);
  EXPECT_MATRIX_NEAR(elastic_energy_gradient(calibrated_parameters(), {kTheta0, 0.4}), Vector2::Zero(),
                     1e-15);
}

TEST(Statics, ActuationForcesSatisfyEquilibrium) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 0.2);
  for (const RobotParameters& p : nominal_and_calibrated()) {
    for (int k = 0; k < 50; ++k) {
      const Configuration psi = random_bent_configuration(rng);
      Vector6 W;
      W << n(rng), n(rng), n(rng), 0.01 * n(rng), 0.01 * n(rng), 0.01 * n(rng);
      const Vector3 tau = actuation_forces(p, psi, W);
      EXPECT_MATRIX_NEAR(equilibrium_residual(p, psi, tau, W), Vector2::Zero(), 1e-12);
      // Eq. (15) is the minimum-norm resolution: no component along Nul(J_q^T) = [1 1 1].
      EXPECT_NEAR(tau.sum(), 0.0, 1e-9);
      // Eq. (14): the homogeneous term adds only its Nul(J_q^T) part.
      const Vector3 xi(n(rng), n(rng), n(rng));
      const Vector3 tau_xi = actuation_forces(p, psi, W, xi);
      EXPECT_MATRIX_NEAR(equilibrium_residual(p, psi, tau_xi, W), Vector2::Zero(), 1e-12);
      EXPECT_MATRIX_NEAR(tau_xi - tau, Vector3::Constant(xi.mean()), 1e-12);
    }
  }
}

TEST(Statics, Equation15ClosedFormAtRankTwo) {
  const RobotParameters p = table_ii_parameters();
  const Configuration psi{deg_to_rad(50.0), deg_to_rad(-30.0)};
  Vector6 W;
  W << 0.1, -0.2, 0.05, 0.001, 0.0, -0.002;
  const Matrix32 Jq = joint_jacobian(p, psi);
  const Vector3 expected = Jq * (Jq.transpose() * Jq).inverse() *
                           (elastic_energy_gradient(p, psi) - twist_jacobian(p, psi).transpose() * W);
  EXPECT_MATRIX_NEAR(actuation_forces(p, psi, W), expected, 1e-12);
}

TEST(Statics, StraightConfigurationHasFiniteForces) {
  // At straight J_q's second column vanishes (rank 1); the pseudo-inverse still applies.
  const RobotParameters p = table_ii_parameters();
  Vector6 W = Vector6::Zero();
  W(0) = 0.1;
  const Configuration psi{kTheta0, 0.0};
  const Vector3 tau = actuation_forces(p, psi, W);
  EXPECT_TRUE(tau.allFinite());
  EXPECT_MATRIX_NEAR(equilibrium_residual(p, psi, tau, W), Vector2::Zero(), 1e-12);
}

}  // namespace
}  // namespace palp::core

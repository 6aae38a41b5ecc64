#include "palp/core/force_sensor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "core_test_helpers.hpp"
#include "eigen_testing.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/screw_metric.hpp"
#include "palp/core/statics.hpp"

namespace palp::core {
namespace {

using testing::nominal_and_calibrated;
using testing::random_bent_configuration;

Vector3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vector3(n(rng), n(rng), n(rng)).normalized();
}

Vector6 pure_force(const Vector3& f) {
  Vector6 W = Vector6::Zero();
  W.head<3>() = f;
  return W;
}

// statics (15) -> sense must return the applied wrench when the wrench agrees with the prior.
class RoundTrip : public ::testing::TestWithParam<int> {
 protected:
  RobotParameters params() const { return nominal_and_calibrated()[GetParam()]; }
};

TEST_P(RoundTrip, XYPlanePrior) {
  const IntrinsicForceSensor sensor(params());
  std::mt19937 rng(100 + GetParam());
  std::uniform_real_distribution<double> f(-0.5, 0.5);
  for (int k = 0; k < 200; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    const Vector6 W = pure_force({f(rng), f(rng), 0.0});
    const SensedWrench s = sensor.sense(psi, actuation_forces(params(), psi, W), WrenchPrior::xy_plane());
    EXPECT_MATRIX_NEAR(s.W_s_B, W, 1e-10);
    EXPECT_LT(s.residual, 1e-14);
    EXPECT_LT(s.prior_misfit, 1e-10);
    EXPECT_MATRIX_NEAR((s.W_sb_B + s.W_isb_B).eval(), s.W_s_B, 1e-14);
  }
}

TEST_P(RoundTrip, PointContactWithFriction) {
  const IntrinsicForceSensor sensor(params());
  std::mt19937 rng(200 + GetParam());
  std::uniform_real_distribution<double> c(-0.5, 0.5);
  for (int k = 0; k < 200; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    const Vector3 n_n = random_unit(rng);
    const Vector3 n_t = n_n.cross(random_unit(rng)).normalized();
    const Vector6 W = pure_force(c(rng) * n_t + c(rng) * n_n);
    const SensedWrench s = sensor.sense(psi, actuation_forces(params(), psi, W),
                                        WrenchPrior::point_contact_with_friction(n_n, n_t));
    // Random planes can nearly contain an insensible force direction, where the prior
    // barely determines it (condition ~1e7): hence 1e-7 N rather than rounding level.
    EXPECT_MATRIX_NEAR(s.W_s_B, W, 1e-7);
    EXPECT_LT(s.prior_misfit, 1e-7);
  }
}

TEST_P(RoundTrip, FrictionlessNormal) {
  const IntrinsicForceSensor sensor(params());
  std::mt19937 rng(300 + GetParam());
  std::uniform_real_distribution<double> c(-0.5, 0.5);
  for (int k = 0; k < 200; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    const Vector3 n = random_unit(rng);
    const Vector6 W = pure_force(c(rng) * n);
    const SensedWrench s =
        sensor.sense(psi, actuation_forces(params(), psi, W), WrenchPrior::frictionless_normal(n));
    EXPECT_MATRIX_NEAR(s.W_s_B, W, 1e-9);
    EXPECT_LT(s.residual, 1e-12);
  }
}

TEST_P(RoundTrip, NoPriorRecoversSensibleWrenches) {
  const IntrinsicForceSensor sensor(params());
  std::mt19937 rng(400 + GetParam());
  std::normal_distribution<double> x(0.0, 0.3);
  for (int k = 0; k < 200; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    // A wrench in range(J_x) (screw metric): exactly what the joints can see.
    const Matrix62 J = twist_jacobian_to_screw_units(twist_jacobian(params(), psi));
    const Vector6 W = wrench_from_screw_units(J * Vector2(x(rng), x(rng)) / 27.0);
    const SensedWrench s = sensor.sense(psi, actuation_forces(params(), psi, W), WrenchPrior::none());
    EXPECT_MATRIX_NEAR(s.W_s_B, W, 1e-10);
    EXPECT_MATRIX_NEAR(s.W_isb_B, Vector6::Zero(), 0.0);
  }
}

TEST_P(RoundTrip, WeightedPriorThatKnowsTheWrench) {
  // S_e = I, W_se = the true wrench (with a moment): the cost is zero at the truth.
  const IntrinsicForceSensor sensor(params());
  std::mt19937 rng(500 + GetParam());
  std::normal_distribution<double> x(0.0, 0.3);
  for (int k = 0; k < 100; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    Vector6 W;
    W << x(rng), x(rng), x(rng), 0.01 * x(rng), 0.01 * x(rng), 0.01 * x(rng);
    const SensedWrench s =
        sensor.sense(psi, actuation_forces(params(), psi, W), WrenchPrior::weighted(Matrix6::Identity(), W));
    EXPECT_MATRIX_NEAR(s.W_s_B, W, 1e-10);
  }
}

TEST_P(RoundTrip, HomogeneousActuationTermIsInvisible) {
  // tau from (14) with any xi differs from (15) by a common mode only.
  const IntrinsicForceSensor sensor(params());
  std::mt19937 rng(600 + GetParam());
  std::uniform_real_distribution<double> f(-0.5, 0.5);
  for (int k = 0; k < 100; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    const Vector6 W = pure_force({f(rng), f(rng), 0.0});
    const Vector3 xi(5 * f(rng), 5 * f(rng), 5 * f(rng));
    const SensedWrench s = sensor.sense(psi, actuation_forces(params(), psi, W, xi), WrenchPrior::xy_plane());
    EXPECT_MATRIX_NEAR(s.W_s_B, W, 1e-10);
  }
}

INSTANTIATE_TEST_SUITE_P(NominalAndCalibrated, RoundTrip, ::testing::Values(0, 1));

TEST(ForceSensor, InvariantToCommonModeTension) {
  const RobotParameters p = table_ii_parameters();
  const IntrinsicForceSensor sensor(p);
  std::mt19937 rng(41);
  std::normal_distribution<double> n(0.0, 0.5);
  for (int k = 0; k < 50; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    const Vector3 tau(n(rng), n(rng), n(rng));
    for (const WrenchPrior& prior :
         {WrenchPrior::none(), WrenchPrior::xy_plane(), WrenchPrior::frictionless_normal(Vector3::UnitX())}) {
      const SensedWrench a = sensor.sense(psi, tau, prior);
      const SensedWrench b = sensor.sense(psi, tau + Vector3::Constant(3.7), prior);
      ASSERT_GT(a.W_s_B.norm(), 1e-3);
      EXPECT_MATRIX_NEAR(b.W_s_B, a.W_s_B, 1e-11) << prior.name();
    }
  }
}

TEST(ForceSensor, TareRemovesModelOffsets) {
  // The "real" robot is stiffer than the model; a baseline at the same configuration
  // (out of contact) cancels the energy term.
  RobotParameters real = table_ii_parameters();
  real.youngs_modulus_primary_pa = real.youngs_modulus_secondary_pa = 75e9;
  const IntrinsicForceSensor sensor(table_ii_parameters());
  const Configuration psi{deg_to_rad(40.0), deg_to_rad(60.0)};
  const Vector6 W = pure_force({0.2, -0.1, 0.0});
  const Vector3 tau_0 = actuation_forces(real, psi, Vector6::Zero()) + Vector3::Constant(1.0);
  const Vector3 tau = actuation_forces(real, psi, W);
  const SensedWrench untared = sensor.sense(psi, tau, WrenchPrior::xy_plane());
  const SensedWrench tared = sensor.sense(psi, tau, WrenchPrior::xy_plane(), tau_0);
  EXPECT_GT((untared.W_s_B - W).norm(), 0.01);
  EXPECT_MATRIX_NEAR(tared.W_s_B, W, 1e-10);
}

TEST(ForceSensor, FrictionlessNormalReportsInconsistency) {
  const RobotParameters p = table_ii_parameters();
  const IntrinsicForceSensor sensor(p);
  const Configuration psi{deg_to_rad(45.0), 0.3};
  // Applied along x, but the prior claims y: the two equations of (16) disagree.
  const Vector3 tau = actuation_forces(p, psi, pure_force({0.3, 0.0, 0.0}));
  const SensedWrench s = sensor.sense(psi, tau, WrenchPrior::frictionless_normal(Vector3::UnitY()));
  EXPECT_GT(s.residual, 1e-4);
  EXPECT_MATRIX_NEAR(s.W_s_B.tail<3>().eval(), Vector3::Zero(), 0.0);
  EXPECT_NEAR(s.W_s_B(0), 0.0, 0.0);
}

TEST(ForceSensor, StraightConfigurationIsFinite) {
  // Rank 1: only the force along u_1 is sensible; the estimate must stay finite.
  const RobotParameters p = table_ii_parameters();
  const IntrinsicForceSensor sensor(p);
  const Configuration psi{kTheta0, 0.5};
  const Vector6 W = pure_force({std::cos(0.5), -std::sin(0.5), 0.0});  // along -u_1's force part
  const SensedWrench s = sensor.sense(psi, actuation_forces(p, psi, W * 0.2), WrenchPrior::xy_plane());
  EXPECT_TRUE(s.W_s_B.allFinite());
  EXPECT_MATRIX_NEAR(s.W_s_B, (W * 0.2).eval(), 1e-10);
}

// Table IV: the actual forces at the three configurations, with joint noise of +-10 g
// uniform, the xy-plane prior of Section IV. The paper reports 0.34 +- 0.83 g on hardware.
TEST(ForceSensor, TableIVAccuracyUnderJointNoise) {
  struct Case {
    Configuration psi;
    std::vector<Vector2> forces_g;
  };
  const std::vector<Case> cases = {
      {{deg_to_rad(60.0), deg_to_rad(0.0)},
       {{5.39, -0.36}, {15.37, -1.02}, {25.34, -1.68}, {35.32, -2.35}, {45.30, -3.01}, {55.28, -3.67}}},
      {{deg_to_rad(30.0), deg_to_rad(-90.0)},
       {{4.62, -2.80}, {13.17, -7.98}, {21.73, -13.16}, {30.28, -18.34}, {38.83, -23.52}, {47.39, -28.70}}},
      {{deg_to_rad(45.0), deg_to_rad(135.0)},
       {{4.10, 3.51}, {11.69, 10.02}, {19.29, 16.53}, {26.88, 23.04}, {34.47, 29.55}, {42.06, 36.05}}},
  };
  for (const RobotParameters& p : nominal_and_calibrated()) {
    const IntrinsicForceSensor sensor(p);
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> noise_g(-10.0, 10.0);
    for (const Case& c : cases) {
      for (const Vector2& f_g : c.forces_g) {
        const Vector6 W = pure_force({grams_to_newtons(f_g(0)), grams_to_newtons(f_g(1)), 0.0});
        const Vector3 tau = actuation_forces(p, c.psi, W);
        constexpr int kTrials = 1000;
        Vector2 abs_error_sum_g = Vector2::Zero();
        for (int k = 0; k < kTrials; ++k) {
          const Vector3 noise(noise_g(rng), noise_g(rng), noise_g(rng));
          const Vector3 tau_noisy = tau + noise * kNewtonsPerGramForce;
          const Vector3 f = sensor.sense(c.psi, tau_noisy, WrenchPrior::xy_plane()).force_B();
          abs_error_sum_g += ((f.head<2>() - W.head<2>()) / kNewtonsPerGramForce).cwiseAbs();
        }
        const Vector2 mean_abs_error_g = abs_error_sum_g / kTrials;
        EXPECT_LT(mean_abs_error_g.maxCoeff(), 1.2)
            << "theta_L " << rad_to_deg(c.psi.theta_L_rad) << " delta " << rad_to_deg(c.psi.delta_rad)
            << " force " << f_g.transpose() << " mean |error| " << mean_abs_error_g.transpose();
        // The noise really reaches the estimate (the test can fail).
        EXPECT_GT(mean_abs_error_g.maxCoeff(), 0.05);
      }
    }
  }
}

TEST(ForceSensor, RejectsBadInput) {
  const IntrinsicForceSensor sensor(table_ii_parameters());
  EXPECT_THROW(sensor.sense({-1.0, 0.0}, Vector3::Zero(), WrenchPrior::none()), std::invalid_argument);
  EXPECT_THROW(sensor.sense({1.0, 0.0}, Vector3(0, NAN, 0), WrenchPrior::none()), std::invalid_argument);
  EXPECT_THROW(WrenchPrior::frictionless_normal(Vector3(1, 1, 0)), std::invalid_argument);
  EXPECT_THROW(WrenchPrior::point_contact_with_friction(Vector3::UnitZ(), Vector3(0, 0.6, 0.8)),
               std::invalid_argument);
  Matrix6 asym = Matrix6::Identity();
  asym(0, 1) = 1.0;
  EXPECT_THROW(WrenchPrior::weighted(asym, Vector6::Zero()), std::invalid_argument);
  EXPECT_THROW(WrenchPrior::weighted(-Matrix6::Identity(), Vector6::Zero()), std::invalid_argument);
  RobotParameters bad = table_ii_parameters();
  bad.length_m = 0.0;
  EXPECT_THROW(IntrinsicForceSensor{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace palp::core

#include "palp/core/screw_analysis.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core_test_helpers.hpp"
#include "eigen_testing.hpp"
#include "palp/core/force_sensor.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/screw_metric.hpp"
#include "palp/core/statics.hpp"

namespace palp::core {
namespace {

using testing::random_bent_configuration;
using testing::table_iii_parameters;

// Orthogonal projector onto the column space of A (A need not be orthonormal: the
// printed table has 4 decimals).
template <typename M>
Matrix6 projector(const M& A) {
  return A * (A.transpose() * A).inverse() * A.transpose();
}

// Columns equal up to sign.
void expect_column_up_to_sign(const Vector6& actual, const Vector6& expected, double tol) {
  const double sign = actual.dot(expected) < 0 ? -1.0 : 1.0;
  EXPECT_MATRIX_NEAR((sign * actual).eval(), expected, tol);
}

TEST(ScrewAnalysis, TableIIICaseStudy2) {
  const ScrewAnalysis a = analyze_screws(table_iii_parameters(), {deg_to_rad(30.0), deg_to_rad(45.0)});
  EXPECT_EQ(a.rank, 2);
  EXPECT_MATRIX_NEAR(a.singular_values, Vector2(26.6912, 26.2796), 0.5e-4);
  EXPECT_MATRIX_NEAR(a.V_x, Matrix2::Identity(), 1e-4);
  Matrix6 U_table;
  U_table << -.5406, -.7066, .4551, -.0039, -.0336, -.0121,  //
      .5406, -.7066, -.4548, .0368, .0006, -.0148,           //
      .6434, .0000, .7654, .0070, .0124, .0022,              //
      -.0265, .0233, .0132, .9993, -.0004, .0001,            //
      -.0265, -.0233, .0061, .0001, .9994, -.0003,           //
      0, -.0190, -.0029, .0003, -.0001, .9998;
  expect_column_up_to_sign(a.U_x.col(0), U_table.col(0), 0.5e-4);
  expect_column_up_to_sign(a.U_x.col(1), U_table.col(1), 0.5e-4);
  // The same signs as the table, by the documented convention.
  EXPECT_MATRIX_NEAR(a.sensible_basis, U_table.leftCols<2>(), 0.5e-4);
  // Insensible basis: compare subspaces, not columns (any orthonormal basis is correct).
  EXPECT_MATRIX_NEAR(projector(a.insensible_basis), projector(U_table.rightCols<4>()), 5e-4);
  EXPECT_MATRIX_NEAR((a.U_x.transpose() * a.U_x).eval(), Matrix6::Identity(), 1e-12);
  EXPECT_NEAR(a.condition_number, 26.6912 / 26.2796, 1e-4);
}

TEST(ScrewAnalysis, TableIIIStraightCaseStudy1) {
  const ScrewAnalysis a = analyze_screws(table_iii_parameters(), {kTheta0, deg_to_rad(45.0)});
  EXPECT_EQ(a.rank, 1);
  EXPECT_NEAR(a.singular_values(0), 27.5182, 0.5e-4);
  EXPECT_EQ(a.singular_values(1), 0.0);
  EXPECT_TRUE(std::isinf(a.condition_number));
  Vector6 u1;
  u1 << -.7066, .7066, 0, -.0257, -.0257, 0;
  expect_column_up_to_sign(a.U_x.col(0), u1, 0.5e-4);
  ASSERT_EQ(a.sensible_screws.size(), 1u);
  // The paper's conclusions 1) and 2): a pure force along z and a pure moment about z are insensible.
  const Matrix6 P = a.insensible_basis * a.insensible_basis.transpose();
  EXPECT_MATRIX_NEAR((P * Vector6::Unit(2)).eval(), Vector6::Unit(2), 1e-12);
  EXPECT_MATRIX_NEAR((P * Vector6::Unit(5)).eval(), Vector6::Unit(5), 1e-12);
  // Both are in Nul(J^T).
  EXPECT_MATRIX_NEAR((a.J_x_psi_mm.transpose() * Vector6::Unit(2)).eval(), Vector2::Zero(), 0.0);
  EXPECT_MATRIX_NEAR((a.J_x_psi_mm.transpose() * Vector6::Unit(5)).eval(), Vector2::Zero(), 0.0);
  EXPECT_MATRIX_NEAR((a.U_x.transpose() * a.U_x).eval(), Matrix6::Identity(), 1e-12);
}

TEST(ScrewAnalysis, SensibleScrewsReproduceTheirWrenches) {
  std::mt19937 rng(17);
  for (int k = 0; k < 20; ++k) {
    const ScrewAnalysis a = analyze_screws(table_ii_parameters(), random_bent_configuration(rng));
    ASSERT_EQ(a.sensible_screws.size(), 2u);
    for (int i = 0; i < 2; ++i) {
      const Screw& s = a.sensible_screws[i];
      ASSERT_FALSE(s.infinite_pitch);
      const Vector6 u = a.sensible_basis.col(i);
      const double k_s = u.head<3>().norm();
      // Eq. (31): u = k [n; r_o x n + lambda n], lengths in mm.
      Vector6 rebuilt;
      rebuilt << k_s * s.direction_B,
          k_s * (s.point_B_m * 1e3).cross(s.direction_B) + k_s * s.pitch_m * 1e3 * s.direction_B;
      EXPECT_MATRIX_NEAR(rebuilt, u, 1e-12);
      EXPECT_NEAR(s.point_B_m.dot(s.direction_B), 0.0, 1e-15);  // the foot of the axis
    }
  }
}

TEST(ScrewAnalysis, PureMomentIsAnInfinitePitchScrew) {
  Vector6 u = Vector6::Zero();
  u(5) = 2.0;
  const Screw s = screw_from_wrench(u);
  EXPECT_TRUE(s.infinite_pitch);
  EXPECT_MATRIX_NEAR(s.direction_B, Vector3::UnitZ(), 0.0);
  Vector6 f = Vector6::Zero();
  f(2) = 1.0;
  const Screw line = screw_from_wrench(f);
  EXPECT_FALSE(line.infinite_pitch);
  EXPECT_EQ(line.pitch_m, 0.0);
}

TEST(ScrewAnalysis, InsensibleWrenchesAreReciprocalToSensibleTwists) {
  // Eq. (29): W_isb^T u_x^i = 0 for i = 1, 2, for the sensor's insensible part.
  std::mt19937 rng(23);
  std::normal_distribution<double> n(0.0, 0.3);
  const RobotParameters p = table_ii_parameters();
  const IntrinsicForceSensor sensor(p);
  for (int k = 0; k < 50; ++k) {
    const Configuration psi = random_bent_configuration(rng);
    const ScrewAnalysis a = analyze_screws(p, psi);
    const Vector3 tau(n(rng), n(rng), n(rng));
    const SensedWrench w = sensor.sense(psi, tau, WrenchPrior::xy_plane());
    const Vector6 W_isb = wrench_to_screw_units(w.W_isb_B);
    const Vector6 W_sb = wrench_to_screw_units(w.W_sb_B);
    ASSERT_GT(W_isb.norm(), 1e-6);  // non-trivial
    EXPECT_MATRIX_NEAR((a.sensible_basis.transpose() * W_isb).eval(), Vector2::Zero(), 1e-12 * W_isb.norm());
    // and W_sb lies in the sensible space.
    EXPECT_MATRIX_NEAR((a.insensible_basis.transpose() * W_sb).eval(), Eigen::Vector4d::Zero(),
                       1e-12 * W_sb.norm());
  }
}

TEST(ScrewAnalysis, ForceNoiseGainMatchesMonteCarlo) {
  const RobotParameters p = table_ii_parameters();
  const IntrinsicForceSensor sensor(p);
  const Configuration psi{deg_to_rad(45.0), deg_to_rad(135.0)};
  const Vector3 u = Vector3(1, 1, 0).normalized();
  const double gain = force_noise_gain(p, psi, u);
  std::mt19937 rng(31);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Vector3 tau0 = actuation_forces(p, psi, Vector6::Zero());
  const WrenchPrior prior = WrenchPrior::frictionless_normal(u);
  double sum = 0, sum2 = 0;
  constexpr int kTrials = 20000;
  for (int k = 0; k < kTrials; ++k) {
    const double f =
        sensor.sense(psi, tau0 + Vector3(noise(rng), noise(rng), noise(rng)), prior).force_B().dot(u);
    sum += f;
    sum2 += f * f;
  }
  const double mean = sum / kTrials;
  const double std_dev = std::sqrt(sum2 / kTrials - mean * mean);
  EXPECT_NEAR(std_dev / gain, 1.0, 0.03);
  // About r / d (the notes' rule of thumb, d ~ 25 mm): well below 1.
  EXPECT_GT(gain, 0.05);
  EXPECT_LT(gain, 0.3);
  // A force along z is insensible at straight.
  EXPECT_TRUE(std::isinf(force_noise_gain(p, {kTheta0, 0.3}, Vector3::UnitZ())));
  EXPECT_THROW(force_noise_gain(p, psi, Vector3(1, 1, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace palp::core

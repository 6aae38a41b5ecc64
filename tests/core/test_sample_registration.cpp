// The sample's registration fitted from marks: exact recovery, both senses of rotation, the
// residual of an over-determined fit, and refused marks.

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "eigen_testing.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/sample_registration.hpp"

namespace palp::core {
namespace {

using Eigen::Vector2d;

std::vector<Vector2d> stage_of(const SampleRegistration& truth, const std::vector<Vector2d>& marks) {
  std::vector<Vector2d> out;
  out.reserve(marks.size());
  for (const auto& k : marks) out.push_back(truth.stage_xy_m(k));
  return out;
}

const std::vector<Vector2d> kCornerMarks = {mm_to_m(Vector2d(0, 0)), mm_to_m(Vector2d(90, 0)),
                                            mm_to_m(Vector2d(0, 35))};

class ExactMarks : public ::testing::TestWithParam<double> {};

TEST_P(ExactMarks, RecoverTheRotationAndOrigin) {
  SampleRegistration truth;
  truth.theta_rad = deg_to_rad(GetParam());
  truth.p_origin_S_m = mm_to_m(Vector2d(95.0, 40.0));
  for (std::size_t n : {2u, 3u}) {
    const std::vector<Vector2d> marks(kCornerMarks.begin(), kCornerMarks.begin() + static_cast<long>(n));
    const RegistrationFit fit = fit_sample_registration(marks, stage_of(truth, marks));
    EXPECT_NEAR(std::remainder(fit.registration.theta_rad - truth.theta_rad, 2 * std::numbers::pi), 0.0,
                1e-12);
    EXPECT_MATRIX_NEAR(fit.registration.p_origin_S_m, truth.p_origin_S_m, 1e-12);
    EXPECT_NEAR(fit.rms_m, 0.0, 1e-12);
    EXPECT_EQ(fit.marks, static_cast<int>(n));
    // And the map back: a point of the sample comes back from its stage position.
    const Vector2d k = mm_to_m(Vector2d(20.0, 17.5));
    EXPECT_MATRIX_NEAR(fit.registration.sample_xy_m(fit.registration.stage_xy_m(k)), k, 1e-12);
  }
}

// Clockwise and counter-clockwise, small and the simulator's half turn.
INSTANTIATE_TEST_SUITE_P(BothWays, ExactMarks, ::testing::Values(180.0, 12.5, -12.5, 90.0, -170.0, 0.0));

TEST(SampleRegistration, HalfTurnMapsTheSampleAsTheSimulatorMountsIt) {
  // The simulator: tip over sample point k at stage position p_ST - k (a half turn).
  const std::vector<Vector2d> stage = {mm_to_m(Vector2d(95, 40)), mm_to_m(Vector2d(5, 40)),
                                       mm_to_m(Vector2d(95, 5))};
  const RegistrationFit fit = fit_sample_registration(kCornerMarks, stage);
  EXPECT_NEAR(std::abs(rad_to_deg(fit.registration.theta_rad)), 180.0, 1e-9);
  EXPECT_MATRIX_NEAR(m_to_mm(fit.registration.stage_xy_m(mm_to_m(Vector2d(70, 17.5)))), Vector2d(25, 22.5),
                     1e-9);
}

TEST(SampleRegistration, ThreeNoisyMarksReportTheirResidual) {
  SampleRegistration truth;
  truth.theta_rad = deg_to_rad(177.0);
  truth.p_origin_S_m = mm_to_m(Vector2d(93.0, 41.0));
  std::vector<Vector2d> stage = stage_of(truth, kCornerMarks);
  // One mark sighted 0.3 mm off along y: the fit spreads it over the three.
  stage[1].y() += mm_to_m(0.3);
  const RegistrationFit fit = fit_sample_registration(kCornerMarks, stage);
  ASSERT_EQ(fit.residuals_m.size(), 3u);
  double sum_sq = 0.0;
  for (double r : fit.residuals_m) sum_sq += r * r;
  EXPECT_NEAR(fit.rms_m, std::sqrt(sum_sq / 3.0), 1e-15);
  EXPECT_GT(m_to_mm(fit.rms_m), 0.05);
  EXPECT_LT(m_to_mm(fit.rms_m), 0.3);
  // The least-squares fit: no small change of the rotation lowers the squared residuals.
  const auto cost = [&](double theta) {
    SampleRegistration r = fit.registration;
    r.theta_rad = theta;
    // The best translation for that rotation is through the centroids.
    Vector2d cK = Vector2d::Zero(), cS = Vector2d::Zero();
    for (std::size_t i = 0; i < 3; ++i) {
      cK += kCornerMarks[i] / 3.0;
      cS += stage[i] / 3.0;
    }
    r.p_origin_S_m = cS - (r.stage_xy_m(cK) - r.p_origin_S_m);
    double c = 0.0;
    for (std::size_t i = 0; i < 3; ++i) c += (r.stage_xy_m(kCornerMarks[i]) - stage[i]).squaredNorm();
    return c;
  };
  const double best = cost(fit.registration.theta_rad);
  EXPECT_NEAR(std::sqrt(best / 3.0), fit.rms_m, 1e-15);
  EXPECT_GT(cost(fit.registration.theta_rad + 1e-4), best);
  EXPECT_GT(cost(fit.registration.theta_rad - 1e-4), best);
}

TEST(SampleRegistration, ManyNoisyMarksStayClose) {
  SampleRegistration truth;
  truth.theta_rad = deg_to_rad(-100.0);
  truth.p_origin_S_m = mm_to_m(Vector2d(50.0, 20.0));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, mm_to_m(0.1));
  std::vector<Vector2d> marks, stage;
  for (int i = 0; i < 20; ++i) {
    marks.push_back(mm_to_m(Vector2d(4.0 * i, 2.0 * (i % 5))));
    stage.push_back(truth.stage_xy_m(marks.back()) + Vector2d(noise(rng), noise(rng)));
  }
  const RegistrationFit fit = fit_sample_registration(marks, stage);
  EXPECT_NEAR(rad_to_deg(fit.registration.theta_rad), -100.0, 0.2);
  EXPECT_LT((fit.registration.p_origin_S_m - truth.p_origin_S_m).norm(), mm_to_m(0.15));
  EXPECT_NEAR(m_to_mm(fit.rms_m), 0.1 * std::sqrt(2.0), 0.05);
}

TEST(SampleRegistration, CoincidentMarksAreRefusedByNumber) {
  const std::vector<Vector2d> marks = {mm_to_m(Vector2d(0, 0)), mm_to_m(Vector2d(50, 0)),
                                       mm_to_m(Vector2d(50.0004, 0))};
  const std::vector<Vector2d> stage = {Vector2d(0, 0), Vector2d(0.05, 0), Vector2d(0.06, 0)};
  try {
    (void)fit_sample_registration(marks, stage);
    FAIL() << "coincident marks accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("marks 2 and 3 coincide"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("(50, 0) mm"));
  }
}

TEST(SampleRegistration, TooFewUnequalOrNonFiniteMarksAreRefused) {
  EXPECT_THROW((void)fit_sample_registration({Vector2d(0, 0)}, {Vector2d(0, 0)}), std::invalid_argument);
  EXPECT_THROW((void)fit_sample_registration({Vector2d(0, 0), Vector2d(0.05, 0)}, {Vector2d(0, 0)}),
               std::invalid_argument);
  EXPECT_THROW((void)fit_sample_registration({Vector2d(0, 0), Vector2d(0.05, 0)},
                                             {Vector2d(0, 0), Vector2d(std::nan(""), 0)}),
               std::invalid_argument);
}

}  // namespace
}  // namespace palp::core

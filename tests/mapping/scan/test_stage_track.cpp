// StageTrack: the stage's path between its status reports.

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "eigen_testing.hpp"
#include "palp/mapping/scan/probe/stage_track.hpp"

namespace palp::scan {
namespace {

using std::chrono::milliseconds;
using Vec = core::Vector3;

// A trapezoidal move along x from rest: acceleration a to speed v, as a stage's planner runs it.
double trapezoid_x(double t, double v, double a) {
  const double ta = v / a;
  return t < ta ? 0.5 * a * t * t : 0.5 * a * ta * ta + v * (t - ta);
}

TEST(StageTrack, ConstantVelocityIsExactBetweenReports) {
  StageTrack track;
  for (int i = 0; i <= 5; ++i) track.add(milliseconds(100 * i), Vec(0.01 * 0.1 * i, 0.002, 0.0), false);
  for (int ms = 100; ms <= 400; ms += 7) {
    const Vec p = track.position_at(milliseconds(ms));
    EXPECT_NEAR(p.x(), 0.01 * ms * 1e-3, 1e-12) << ms;
    EXPECT_NEAR(p.y(), 0.002, 1e-12);
    EXPECT_NEAR(track.velocity_at(milliseconds(ms)).x(), 0.01, 1e-9) << ms;
  }
}

TEST(StageTrack, FollowsTheAccelerationFromRestWhereAChordWouldNot) {
  // 10 mm/s reached at 200 mm/s^2: 50 ms and 0.25 mm of acceleration, reports every 100 ms.
  const double v = 0.010;
  const double a = 0.200;
  StageTrack track;
  track.add(milliseconds(0), Vec::Zero(), true);
  for (int i = 1; i <= 4; ++i) track.add(milliseconds(100 * i), Vec(trapezoid_x(0.1 * i, v, a), 0, 0), false);
  double worst = 0.0;
  double worst_chord = 0.0;
  for (int ms = 0; ms <= 400; ms += 2) {
    const double truth = trapezoid_x(ms * 1e-3, v, a);
    worst = std::max(worst, std::abs(track.position_at(milliseconds(ms)).x() - truth));
    if (ms <= 100) worst_chord = std::max(worst_chord, std::abs(truth - trapezoid_x(0.1, v, a) * ms / 100.0));
  }
  EXPECT_LT(worst, 0.03e-3) << "the Hermite track must follow the start within 0.03 mm";
  EXPECT_GT(worst_chord, 0.1e-3) << "a straight chord is off by more than 0.1 mm: the test would not tell";
}

TEST(StageTrack, VelocityIsTheDerivativeOfThePosition) {
  StageTrack track;
  track.add(milliseconds(0), Vec::Zero(), true);
  track.add(milliseconds(90), Vec(0.4e-3, 0.1e-3, 0), false);
  track.add(milliseconds(200), Vec(1.5e-3, 0.3e-3, 0.01e-3), false);
  track.add(milliseconds(310), Vec(2.3e-3, 0.4e-3, 0.01e-3), true);
  const auto h = std::chrono::microseconds(1);
  for (int ms : {10, 45, 89, 120, 199, 250, 300}) {
    const auto t = milliseconds(ms);
    const Vec fd = (track.position_at(t + h) - track.position_at(t - h)) / 2e-6;
    EXPECT_MATRIX_NEAR(track.velocity_at(t), fd, 1e-6) << "at " << ms << " ms";
  }
}

TEST(StageTrack, OutsideItsSpanItStandsAtItsEnds) {
  StageTrack track;
  track.add(milliseconds(100), Vec(1e-3, 0, 0), true);
  track.add(milliseconds(200), Vec(2e-3, 0, 0), true);
  EXPECT_EQ(track.position_at(milliseconds(50)), Vec(1e-3, 0, 0));
  EXPECT_EQ(track.position_at(milliseconds(250)), Vec(2e-3, 0, 0));
  EXPECT_EQ(track.velocity_at(milliseconds(250)), Vec::Zero());
}

TEST(StageTrack, RefusesReportsOutOfOrderAndNonFinitePositions) {
  StageTrack track;
  EXPECT_THROW((void)track.position_at(milliseconds(0)), std::logic_error);
  track.add(milliseconds(100), Vec::Zero(), true);
  EXPECT_THROW(track.add(milliseconds(50), Vec::Zero(), true), std::invalid_argument);
  EXPECT_THROW(track.add(milliseconds(150), Vec(NAN, 0, 0), true), std::invalid_argument);
  track.add(milliseconds(100), Vec(1e-3, 0, 0), true);  // the same instant: replaced
  EXPECT_EQ(track.size(), 1u);
  EXPECT_EQ(track.position_at(milliseconds(100)), Vec(1e-3, 0, 0));
}

}  // namespace
}  // namespace palp::scan

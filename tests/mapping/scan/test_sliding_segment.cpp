// SlidingSegment on the in-process simulator (20 ms load-cell latency, 80 Hz, 10 g noise,
// Coulomb friction mu = 0.3, 200 mm/s^2 stage acceleration), checked against the world's
// ground truth at the instant each reading's force acted.

#include <atomic>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "palp/core/notation.hpp"
#include "palp/core/wrench_prior.hpp"
#include "palp/mapping/field/reading_bins.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/probe/sliding_segment.hpp"
#include "palp/mapping/scan/probe/streamed_move.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::read_fixture;
using testing::ScanHarness;

// A background row of the one-ball fixture's world along x, 7 mm and more from every ball.
constexpr double kRowY = 31.0;
constexpr double kRowStartX = 40.0;
constexpr double kRowEndX = 88.0;
constexpr double kFeed = 600.0;  // 10 mm/s

struct SlideFixture {
  ScanHarness h;
  ProbeCycle cycle;
  double contact_z_mm = 0.0;
  std::optional<core::Vector3> tare;

  explicit SlideFixture(const std::string& text)
      : h(edit(text, "contact_threshold_g = 3", "contact_threshold_g = 3\nmethod = \"threshold\"")),
        cycle(h.config(), h.rig(), h.psi()) {
    if (auto s = h.rig().robot.set_configuration(h.psi()); !s) throw std::runtime_error(s.error().describe());
    probe_at(kRowStartX, kRowY);
  }
  // Contact and the baseline from one discrete probe (the threshold method: the crossing, as a
  // continuous scan's registration finds it, and a value even where the limit is set low).
  void probe_at(double x_mm, double y_mm) {
    auto o = cycle.probe(0, 0, x_mm, y_mm, true);
    if (!o) throw std::runtime_error(o.error().describe());
    contact_z_mm = o->sample.contact_z_mm;
    tare = cycle.tare_tau_N();
  }
  // Puts the tip at the probe depth over stage (x, y).
  void press_at(double x_mm, double y_mm = kRowY) {
    const double depth = h.config().probe.depth_mm;
    auto& stage = h.rig().stage;
    auto up = stage.move_to(core::mm_to_m(core::Vector3(x_mm, y_mm, contact_z_mm - 1.0)), 1200);
    if (!up) throw std::runtime_error(up.error().describe());
    auto down = stage.move_to(core::mm_to_m(core::Vector3(x_mm, y_mm, contact_z_mm + depth)), 120);
    if (!down) throw std::runtime_error(down.error().describe());
  }
  SlidingSegment segment(SlidingOptions options = {}) {
    return SlidingSegment(h.rig(), h.config().robot.parameters, h.psi(), h.config().geometry.R_BS(), tare,
                          options);
  }
  SlidingOutcome slide_to(double x_mm, SlidingOptions options = {}, double y_mm = kRowY) {
    SlidingSegment s = segment(options);
    auto out = s.slide(core::mm_to_m(core::Vector3(x_mm, y_mm, contact_z_mm + h.config().probe.depth_mm)),
                       kFeed, core::Vector3::UnitZ());
    if (!out) throw std::runtime_error(out.error().describe());
    return *out;
  }
};

std::string fixture() { return read_fixture("test_one_ball.toml"); }

TEST(SlidingSegment, PlacesEveryReadingWithinATenthOfAMillimetreOfTheTrueStagePosition) {
  SlideFixture f(fixture());
  f.press_at(kRowStartX);
  const SlidingOutcome out = f.slide_to(kRowEndX);
  ASSERT_FALSE(out.over_limit);
  // 48 mm at 10 mm/s, 80 readings a second.
  ASSERT_GT(out.readings.size(), 350u);
  double worst_mm = 0.0;
  double worst_uncorrected_mm = 0.0;
  const double latency_s = f.h.world().config().load_cells.latency_ms * 1e-3;
  for (const SlidingReading& r : out.readings) {
    const Eigen::Vector3d truth_mm = f.h.world().contact_at(r.time).stage_mm;
    worst_mm = std::max(worst_mm, (core::m_to_mm(r.p_SO_S) - truth_mm).norm());
    // Without the latency correction the reading would sit where the stage was on arrival.
    const Eigen::Vector3d ahead_mm = core::m_to_mm(Eigen::Vector3d(r.p_SO_S + latency_s * r.v_S));
    worst_uncorrected_mm = std::max(worst_uncorrected_mm, (ahead_mm - truth_mm).norm());
  }
  EXPECT_LT(worst_mm, 0.1);
  EXPECT_GT(worst_uncorrected_mm, 0.15)
      << "the latency must matter at this speed, else the test tells nothing";
  // The row was covered end to end, at the commanded speed in its middle.
  EXPECT_NEAR(core::m_to_mm(out.readings.front().p_SO_S.x()), kRowStartX, 0.2);
  EXPECT_NEAR(core::m_to_mm(out.readings.back().p_SO_S.x()), kRowEndX, 0.2);
  EXPECT_NEAR(core::m_to_mm(out.readings[out.readings.size() / 2].v_S.x()), 10.0, 0.3);
}

struct PriorErrors {
  double friction_prior = 0.0;      // |mean sensed normal - mean true normal| / mean true normal
  double frictionless_prior = 0.0;  // the same with the frictionless-normal prior
  double mu = 0.0;                  // mean sensed friction / mean sensed normal
  double true_mu = 0.0;
};

PriorErrors prior_errors(SlideFixture& f, const SlidingOutcome& out) {
  const core::IntrinsicForceSensor sensor(f.h.config().robot.parameters);
  const core::Vector3 n_B = f.h.config().geometry.R_BS() * core::Vector3::UnitZ();
  const core::WrenchPrior frictionless = core::WrenchPrior::frictionless_normal(n_B);
  double sensed = 0.0, sensed_frictionless = 0.0, truth = 0.0, friction = 0.0, true_friction = 0.0;
  int n = 0;
  for (const SlidingReading& r : out.readings) {
    // The steady part of the row: the speed reached, friction fully developed.
    if (core::m_to_mm(r.v_S.norm()) < 9.0) continue;
    const auto c = f.h.world().contact_at(r.time);
    const double true_normal = c.F_T_B.dot(c.normal_B);
    truth += true_normal;
    true_friction += (c.F_T_B - true_normal * c.normal_B).norm();
    sensed += r.normal_N;
    friction += r.friction_N;
    sensed_frictionless += sensor.sense(f.h.psi(), r.tau_N, frictionless, f.tare).force_B().dot(n_B);
    ++n;
  }
  EXPECT_GT(n, 180);
  PriorErrors e;
  e.friction_prior = std::abs(sensed - truth) / truth;
  e.frictionless_prior = std::abs(sensed_frictionless - truth) / truth;
  e.mu = friction / sensed;
  e.true_mu = true_friction / truth;
  return e;
}

TEST(SlidingSegment, TheFrictionPriorSeparatesNormalForceAndFrictionInBothDirections) {
  // Rows along stage y with the robot bent at delta = 45 deg: the friction and the normal force
  // both load the bending that the load cells see, so a prior without friction takes part of the
  // friction for normal force (at delta = 0 the two would be sensed apart, and along stage x,
  // i.e. the base's z, the friction would lie in the bending plane and not be told from the
  // normal force at all, Eq. (30)).
  SlideFixture f(edit(fixture(), "delta_deg = 0", "delta_deg = 45"));
  ASSERT_DOUBLE_EQ(f.h.world().config().phantom.friction_coefficient, 0.3);
  // A column between the 9.51 mm ball (sample x 45) and the 6.34 mm one (sample x 20): 12.5 mm
  // from both centres, over sample y 5.5 .. 29.5.
  const auto balls = f.h.world().inclusion_stage_xy_mm();
  ASSERT_EQ(balls.size(), 3u);
  const double column_x = balls[1].x() + 12.5;
  const double start_y = balls[1].y() - 12.0;
  const double end_y = balls[1].y() + 12.0;
  f.probe_at(column_x, start_y);
  f.press_at(column_x, start_y);
  const SlidingOutcome forth = f.slide_to(column_x, SlidingOptions{}, end_y);
  const PriorErrors e_forth = prior_errors(f, forth);
  const SlidingOutcome back = f.slide_to(column_x, SlidingOptions{}, start_y);
  const PriorErrors e_back = prior_errors(f, back);
  for (const PriorErrors& e : {e_forth, e_back}) {
    EXPECT_NEAR(e.true_mu, 0.3, 0.01);
    EXPECT_LT(e.friction_prior, 0.05) << "the friction prior's normal force within 5 % of the truth";
    EXPECT_GT(e.frictionless_prior, e.friction_prior) << "the frictionless prior must do worse while sliding";
    // Friction opposes the tip's motion over the sample: positive along n_t both ways.
    EXPECT_NEAR(e.mu, 0.3, 0.06);
  }
}

// Where along a row the binned normal force peaks: the parabola through the largest bin and
// its neighbours.
double peak_x_mm(const SlidingOutcome& out, double x0_mm, double x1_mm, double y_mm) {
  const field::FieldGeometry row{static_cast<int>(std::lround((x1_mm - x0_mm) / 0.5)) + 1, 1, x0_mm, y_mm,
                                 0.5};
  field::ReadingBins bins(row, 0.5);
  for (const SlidingReading& r : out.readings) {
    const core::Vector3 p_mm = core::m_to_mm(r.p_SO_S);
    bins.add(p_mm.x(), y_mm, r.normal_N);
  }
  int best = 1;
  for (int i = 1; i + 1 < row.nx; ++i) {
    if (bins.mean(i, 0) > bins.mean(best, 0)) best = i;
  }
  const double a = bins.mean(best - 1, 0), b = bins.mean(best, 0), c = bins.mean(best + 1, 0);
  const double offset = 0.5 * (a - c) / (a - 2.0 * b + c);
  return row.x_mm(best) + offset * row.step_mm;
}

TEST(SlidingSegment, ABallShowsWhereItIsWhicheverWayTheRowRuns) {
  // Over the 6.34 mm ball: forth and back at 10 mm/s the 20 ms latency would shift the peak
  // by 0.2 mm each way if the readings were not placed back by it. One row's peak scatters by
  // about 0.15 mm with the noise: the mean over five seeds tells the two apart.
  double sum_apart_mm = 0.0;
  const int seeds[] = {7, 8, 9, 10, 11};
  for (const int seed : seeds) {
    SlideFixture f(edit(fixture(), "seed = 7", "seed = " + std::to_string(seed)));
    const auto balls = f.h.world().inclusion_stage_xy_mm();
    ASSERT_EQ(balls.size(), 3u);
    const Eigen::Vector2d& ball = balls[0];
    const double x0 = ball.x() - 10.0;
    const double x1 = ball.x() + 10.0;
    f.probe_at(x0, ball.y());
    f.press_at(x0, ball.y());
    const SlidingOutcome forth = f.slide_to(x1, SlidingOptions{}, ball.y());
    const SlidingOutcome back = f.slide_to(x0, SlidingOptions{}, ball.y());
    const double peak_forth = peak_x_mm(forth, x0, x1, ball.y());
    const double peak_back = peak_x_mm(back, x0, x1, ball.y());
    EXPECT_NEAR(peak_forth, ball.x(), 0.5) << "seed " << seed;
    EXPECT_NEAR(peak_back, ball.x(), 0.5) << "seed " << seed;
    std::printf("seed %d: peak forth %.3f mm, back %.3f mm, ball at %.3f mm\n", seed, peak_forth, peak_back,
                ball.x());
    sum_apart_mm += peak_forth - peak_back;
  }
  EXPECT_LT(std::abs(sum_apart_mm) / std::size(seeds), 0.2) << "the two directions must agree";
}

TEST(SlidingSegment, TheForceLimitHaltsTheStageAtOnceAndKeepsItsPosition) {
  // The background pushes back about 0.22 N (23 g): a 15 g limit trips at the first readings.
  SlideFixture f(edit(fixture(), "safety_force_limit_g = 400", "safety_force_limit_g = 15"));
  f.press_at(kRowStartX);
  SlidingOptions options;
  options.safety_force_limit_N = core::grams_to_newtons(15.0);
  const SlidingOutcome out = f.slide_to(kRowEndX, options);
  EXPECT_TRUE(out.over_limit);
  const Eigen::Vector3d stopped_mm = f.h.world().contact().stage_mm;
  EXPECT_LT(stopped_mm.x(), kRowStartX + 2.0) << "halted near the start, not at the end of the row";
  auto p = f.h.rig().stage.position_m();
  ASSERT_TRUE(p) << p.error().describe();
  EXPECT_LT((core::m_to_mm(*p) - stopped_mm).norm(), 0.01) << "the controller still knows where it is";
  EXPECT_EQ(f.h.world().status(devices::sim::Unit::kStage).state, devices::sim::StageState::kIdle);
}

TEST(SlidingSegment, AStopRequestHaltsTheSlide) {
  SlideFixture f(fixture());
  f.press_at(kRowStartX);
  std::atomic<bool> stop{true};
  SlidingSegment s = f.segment();
  s.set_stop_request(&stop);
  auto out = s.slide(core::mm_to_m(core::Vector3(kRowEndX, kRowY, f.contact_z_mm + 0.5)), kFeed,
                     core::Vector3::UnitZ());
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_TRUE(out->stopped);
  EXPECT_LT(f.h.world().contact().stage_mm.x(), kRowStartX + 1.0);
}

TEST(SlidingSegment, RefusesASegmentThatDoesNotSlide) {
  SlideFixture f(fixture());
  f.press_at(kRowStartX);
  SlidingSegment s = f.segment();
  const core::Vector3 here = core::mm_to_m(core::Vector3(kRowStartX, kRowY, f.contact_z_mm + 0.5));
  EXPECT_THROW((void)s.slide(here, kFeed, core::Vector3::UnitZ()), std::invalid_argument);
  EXPECT_THROW((void)s.slide(here + core::Vector3(0.01, 0, 0), 0.0, core::Vector3::UnitZ()),
               std::invalid_argument);
  EXPECT_THROW((void)s.slide(here + core::Vector3(0.01, 0, 0), kFeed, core::Vector3(0, 0, 2)),
               std::invalid_argument);
}

TEST(StreamedMove, PredictsAMovesTimeAsGrblPlansIt) {
  rig::StageLimits limits;
  limits.max_rate_mm_per_min = {3000.0, 3000.0, 1200.0};
  limits.acceleration_mm_per_s2 = {200.0, 200.0, 100.0};
  const auto seconds = [&](const core::Vector3& d_mm, double feed) {
    return std::chrono::duration<double>(predicted_move_time(core::mm_to_m(d_mm), feed, limits)).count();
  };
  // 25 mm at 38 mm/s: a trapezoid, 25 / 38 + 38 / 200 s.
  EXPECT_NEAR(seconds({0.0, 25.0, 0.0}, 2280.0), 25.0 / 38.0 + 38.0 / 200.0, 1e-9);
  // 1 mm never reaches 38 mm/s: a triangle, 2 sqrt(1 / 200) s.
  EXPECT_NEAR(seconds({1.0, 0.0, 0.0}, 2280.0), 2.0 * std::sqrt(1.0 / 200.0), 1e-9);
  // Along Z the slower axis' rate and acceleration cap it (1200 mm/min, 100 mm/s^2).
  EXPECT_NEAR(seconds({0.0, 0.0, 10.0}, 3000.0), 10.0 / 20.0 + 20.0 / 100.0, 1e-9);
  // Diagonally each axis' share caps the move: 3-4-5 in x and z, z takes 0.8 of it.
  const double rate = std::min(50.0, 20.0 / 0.8);
  const double accel = std::min(200.0 / 0.6, 100.0 / 0.8);
  EXPECT_NEAR(seconds({30.0, 0.0, 40.0}, 6000.0), 50.0 / rate + rate / accel, 1e-9);
  EXPECT_EQ(predicted_move_time(core::Vector3::Zero(), 600.0, limits).count(), 0);
}

// With the stage's limits the status polls are timed to the predicted end: the report that sees
// the stage standing comes kEndMargin after it, not up to a period (100 ms) later.
TEST(SlidingSegment, WithTheStagesLimitsTheEndIsSeenJustAfterItCame) {
  const auto end_seen_after_s = [](bool with_limits, double to_x_mm) {
    SlideFixture f(fixture());
    f.press_at(kRowStartX);
    SlidingOptions options;
    if (with_limits) options.stage = f.h.config().stage;
    const SlidingOutcome out = f.slide_to(to_x_mm, options);
    // The truth: when the simulated stage stopped (its position no longer changing).
    const auto& reports = out.reports;
    const auto first = reports.front().time;
    const auto last = reports.back().time;
    std::chrono::nanoseconds stopped = last;
    for (auto t = first; t < last; t += std::chrono::milliseconds(1)) {
      if ((f.h.world().contact_at(t).stage_mm - f.h.world().contact_at(last).stage_mm).norm() < 1e-6) {
        stopped = t;
        break;
      }
    }
    return std::chrono::duration<double>(last - stopped).count();
  };
  double with_sum = 0.0, without_sum = 0.0;
  const double ends_mm[] = {kRowEndX, kRowEndX - 3.3, kRowEndX - 7.1, kRowEndX - 11.9};
  for (const double x : ends_mm) {
    const double with = end_seen_after_s(true, x);
    const double without = end_seen_after_s(false, x);
    std::printf("slide to x = %.1f mm: end seen %.0f ms after it came with the limits, %.0f ms without\n", x,
                with * 1e3, without * 1e3);
    EXPECT_LE(with, 0.035) << "to x = " << x;
    with_sum += with;
    without_sum += without;
  }
  EXPECT_LT(with_sum, without_sum) << "the polls on a plain grid see the end later";
}

}  // namespace
}  // namespace palp::scan

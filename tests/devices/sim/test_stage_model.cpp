#include <chrono>

#include <gtest/gtest.h>

#include "eigen_testing.hpp"
#include "palp/devices/sim/stage_model.hpp"

namespace palp::devices::sim {
namespace {

using namespace std::chrono_literals;
using Eigen::Vector3d;

Duration secs(double s) { return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s)); }
double to_s(Duration d) { return std::chrono::duration<double>(d).count(); }

AxesConfig test_axes() {
  AxesConfig c;
  c.min_mm = {0, 0, 0};
  c.max_mm = {100, 50, 40};
  c.max_rate_mm_per_min = {1200, 1200, 600};
  c.acceleration_mm_per_s2 = {100, 100, 50};
  c.initial_mm = {10, 10, 10};
  c.home_mm = {0, 0, 0};
  c.homing_feed_mm_per_min = 600;
  return c;
}

TEST(StageModel, TrapezoidalProfileOfASingleAxisMove) {
  StageModel stage(test_axes(), "stage");
  // 10 mm at 10 mm/s, a = 100 mm/s^2: 0.1 s and 0.5 mm to accelerate, 9 mm cruise (0.9 s),
  // 0.1 s to stop: 1.1 s in all.
  ASSERT_EQ(stage.queue_move(Duration::zero(), {20, 10, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  EXPECT_NEAR(to_s(stage.motion_end_time(Duration::zero())), 1.1, 1e-9);
  EXPECT_NEAR(stage.position_mm(secs(0.05)).x(), 10 + 0.5 * 100 * 0.05 * 0.05, 1e-9);
  EXPECT_NEAR(stage.position_mm(secs(0.55)).x(), 10 + 0.5 + 10 * 0.45, 1e-9);
  EXPECT_NEAR(stage.velocity_mm_per_s(secs(0.55)).x(), 10.0, 1e-9);
  EXPECT_NEAR(stage.position_mm(secs(1.05)).x(), 20 - 0.5 * 100 * 0.05 * 0.05, 1e-9);
  EXPECT_EQ(stage.status(secs(0.5)).state, StageState::kRun);
  EXPECT_NEAR(stage.status(secs(0.5)).feed_mm_per_min, 600, 1e-6);
  EXPECT_EQ(stage.status(secs(1.2)).state, StageState::kIdle);
  EXPECT_MATRIX_NEAR(stage.position_mm(secs(5)), Vector3d(20, 10, 10), 1e-12);
}

TEST(StageModel, ShortMoveIsATriangleAndDiagonalRespectsEveryAxis) {
  StageModel stage(test_axes(), "stage");
  // 0.5 mm: peak speed sqrt(a L) = sqrt(50), duration 2 sqrt(L / a).
  EXPECT_NEAR(to_s(stage.block_duration({0, 0, 0}, {0.5, 0, 0}, 6000, MoveKind::kFeed)),
              2 * std::sqrt(0.5 / 100), 1e-9);
  // Z alone is limited to 10 mm/s and 50 mm/s^2 even when a rapid is asked.
  const double tz = to_s(stage.block_duration({0, 0, 0}, {0, 0, 10}, 0, MoveKind::kRapid));
  EXPECT_NEAR(tz, 10.0 / 10.0 + 10.0 / 50.0, 1e-9);
  // Diagonal X/Z at 45 deg: the Z component limits path speed to 10 / cos45.
  const double L = std::sqrt(200.0);
  const double v = 10.0 / std::sqrt(0.5), a = 50.0 / std::sqrt(0.5);
  EXPECT_NEAR(to_s(stage.block_duration({0, 0, 0}, {10, 0, 10}, 0, MoveKind::kRapid)), L / v + v / a, 1e-9);
}

TEST(StageModel, QueuedMovesAndDwellRunBackToBack) {
  StageModel stage(test_axes(), "stage");
  const Duration d1 = stage.block_duration({10, 10, 10}, {20, 10, 10}, 600, MoveKind::kFeed);
  const Duration d2 = stage.block_duration({20, 10, 10}, {20, 20, 10}, 300, MoveKind::kFeed);
  ASSERT_EQ(stage.queue_move(Duration::zero(), {20, 10, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  stage.queue_dwell(Duration::zero(), 500ms);
  ASSERT_EQ(stage.queue_move(Duration::zero(), {20, 20, 10}, 300, MoveKind::kFeed), MoveResult::kQueued);
  EXPECT_EQ(stage.status(Duration::zero()).planned_blocks, 3u);
  EXPECT_NEAR(to_s(stage.motion_end_time(Duration::zero())), to_s(d1 + 500ms + d2), 1e-9);
  EXPECT_MATRIX_NEAR(stage.position_mm(d1 + 250ms), Vector3d(20, 10, 10), 1e-12);  // dwelling
  EXPECT_EQ(stage.status(d1 + 250ms).state, StageState::kRun);
  EXPECT_MATRIX_NEAR(stage.position_mm(d1 + 500ms + d2), Vector3d(20, 20, 10), 1e-9);
}

TEST(StageModel, SoftLimitRaisesAlarmTwoAndLocksUntilUnlock) {
  StageModel stage(test_axes(), "stage");
  EXPECT_EQ(stage.queue_move(1s, {10, 60, 10}, 600, MoveKind::kFeed), MoveResult::kSoftLimitAlarm);
  const auto s = stage.status(2s);
  EXPECT_EQ(s.state, StageState::kAlarm);
  EXPECT_EQ(s.alarm_code, 2);
  EXPECT_FALSE(s.position_lost);
  EXPECT_MATRIX_NEAR(s.position_mm, Vector3d(10, 10, 10), 1e-12);
  EXPECT_EQ(stage.queue_move(2s, {20, 10, 10}, 600, MoveKind::kFeed), MoveResult::kLocked);
  stage.unlock(3s);
  EXPECT_EQ(stage.queue_move(3s, {20, 10, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  // A jog outside travel is refused without an alarm.
  EXPECT_EQ(stage.queue_move(3s, {-1, 10, 10}, 600, MoveKind::kJog), MoveResult::kJogOutOfTravel);
  EXPECT_NE(stage.status(3s).state, StageState::kAlarm);
  EXPECT_EQ(stage.queue_move(3s, {20, 10, 10}, 0, MoveKind::kFeed), MoveResult::kBadFeed);
}

TEST(StageModel, WithoutSoftLimitsTheHardLimitStopsTheMoveAtTheEdge) {
  AxesConfig c = test_axes();
  c.soft_limits = false;
  StageModel stage(c, "stage");
  ASSERT_EQ(stage.queue_move(Duration::zero(), {10, 60, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  const Duration end = stage.motion_end_time(Duration::zero());
  const auto s = stage.status(end + 1s);
  EXPECT_EQ(s.state, StageState::kAlarm);
  EXPECT_EQ(s.alarm_code, 1);
  EXPECT_TRUE(s.position_lost);
  EXPECT_NEAR(s.position_mm.y(), 50.0, 1e-6);
}

TEST(StageModel, FeedHoldDeceleratesAndResumeFinishes) {
  StageModel stage(test_axes(), "stage");
  ASSERT_EQ(stage.queue_move(Duration::zero(), {30, 10, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  const Duration plain_end = stage.motion_end_time(Duration::zero());
  stage.feed_hold(secs(0.6));  // cruising at 10 mm/s, at x = 10 + 0.5 + 5
  EXPECT_EQ(stage.status(secs(0.62)).state, StageState::kHold);
  EXPECT_FALSE(stage.status(secs(0.62)).hold_complete);
  EXPECT_TRUE(stage.status(secs(0.8)).hold_complete);
  EXPECT_NEAR(stage.position_mm(secs(5)).x(), 15.5 + 10.0 * 10.0 / (2 * 100), 1e-9);
  EXPECT_EQ(stage.motion_end_time(secs(5)), Duration::max());
  stage.resume(secs(5));
  const Duration end = stage.motion_end_time(secs(5));
  EXPECT_GT(end, plain_end + 4s);
  EXPECT_MATRIX_NEAR(stage.position_mm(end), Vector3d(30, 10, 10), 1e-9);
  EXPECT_EQ(stage.status(end).state, StageState::kIdle);
}

TEST(StageModel, HomingGoesHomeAndMarksHomed) {
  StageModel stage(test_axes(), "stage");
  EXPECT_FALSE(stage.status(Duration::zero()).homed);
  ASSERT_EQ(stage.home(Duration::zero()), MoveResult::kQueued);
  EXPECT_EQ(stage.status(secs(0.1)).state, StageState::kHome);
  const Duration end = stage.motion_end_time(Duration::zero());
  EXPECT_GT(end, 1s);  // 17.3 mm at 10 mm/s
  const auto s = stage.status(end);
  EXPECT_EQ(s.state, StageState::kIdle);
  EXPECT_TRUE(s.homed);
  EXPECT_MATRIX_NEAR(s.position_mm, Vector3d::Zero(), 1e-9);
}

TEST(StageModel, InjectedAlarmStopsTheChosenMoveAtItsFraction) {
  StageModel stage(test_axes(), "stage");
  stage.schedule_alarm(Duration::zero(), AlarmFault{1, 1, 0.5, true});  // the second move
  ASSERT_EQ(stage.queue_move(Duration::zero(), {20, 10, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  const Duration first_end = stage.motion_end_time(Duration::zero());
  ASSERT_EQ(stage.queue_move(first_end, {40, 10, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  const Duration end = stage.motion_end_time(first_end);
  EXPECT_FALSE(stage.alarm_event(end - 1ms).has_value());
  const auto event = stage.alarm_event(end);
  ASSERT_TRUE(event.has_value());
  EXPECT_EQ(event->code, 1);
  const auto s = stage.status(end + 1s);
  EXPECT_EQ(s.state, StageState::kAlarm);
  EXPECT_TRUE(s.position_lost);
  EXPECT_NEAR(s.position_mm.x(), 30.0, 1e-6);
  EXPECT_EQ(stage.queue_move(end + 1s, {20, 10, 10}, 600, MoveKind::kFeed), MoveResult::kLocked);
}

TEST(StageModel, SoftResetLosesPositionOnlyWhileMoving) {
  StageModel stage(test_axes(), "stage");
  stage.soft_reset(1s);
  EXPECT_EQ(stage.status(1s).state, StageState::kIdle);
  ASSERT_EQ(stage.queue_move(1s, {20, 10, 10}, 600, MoveKind::kFeed), MoveResult::kQueued);
  stage.soft_reset(secs(1.5));
  const auto s = stage.status(2s);
  EXPECT_EQ(s.state, StageState::kAlarm);
  EXPECT_EQ(s.alarm_code, 3);
  EXPECT_TRUE(s.position_lost);
  EXPECT_NEAR(s.position_mm.x(), 10 + 0.5 + 10 * 0.4, 1e-9);
}

TEST(StageModel, JogCancelStopsTheJog) {
  StageModel stage(test_axes(), "stage");
  ASSERT_EQ(stage.queue_move(Duration::zero(), {60, 10, 10}, 600, MoveKind::kJog), MoveResult::kQueued);
  EXPECT_EQ(stage.status(1s).state, StageState::kJog);
  stage.jog_cancel(1s);
  const Duration end = stage.motion_end_time(1s);
  EXPECT_NEAR(to_s(end), 1.1, 1e-9);
  EXPECT_NEAR(stage.position_mm(end).x(), 10 + 0.5 + 9 + 0.5, 1e-9);
  EXPECT_EQ(stage.status(end).state, StageState::kIdle);
}

TEST(StageModel, QueriesDoNotChangeTheAnswer) {
  StageModel a(test_axes(), "stage"), b(test_axes(), "stage");
  for (auto* s : {&a, &b})
    ASSERT_EQ(s->queue_move(Duration::zero(), {37, 31, 3}, 900, MoveKind::kFeed), MoveResult::kQueued);
  for (int i = 0; i < 1000; ++i) (void)a.status(Duration(std::chrono::milliseconds(i)));
  EXPECT_MATRIX_NEAR(a.position_mm(secs(1.234)), b.position_mm(secs(1.234)), 0.0);
  EXPECT_EQ(a.motion_end_time(Duration::zero()), b.motion_end_time(Duration::zero()));
}

}  // namespace
}  // namespace palp::devices::sim

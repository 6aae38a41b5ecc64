#include "fake_positioner.hpp"

#include <utility>

namespace palp::devices {

FakePositioner::FakePositioner(const core::Vector3& min_m, const core::Vector3& max_m,
                               const core::Vector3& max_rate_mm_per_min, const core::Vector3& start_m)
    : min_m_(min_m), max_m_(max_m), max_rate_mm_per_min_(max_rate_mm_per_min), p_S_m_(start_m) {}

std::optional<DeviceError> FakePositioner::take_failure() { return std::exchange(fail_next_, std::nullopt); }

Status FakePositioner::connect() {
  if (auto e = take_failure()) return *e;
  ++connects_;
  return ok();
}

Expected<core::Vector3> FakePositioner::position_m() {
  if (auto e = take_failure()) return *e;
  return p_S_m_;
}

Status FakePositioner::move(const core::Vector3& target_m, double feed_mm_per_min, bool relative) {
  if (auto e = take_failure()) return *e;
  if (emergency_ && emergency_->load() && !position_lost_) {
    ++emergency_stops_;
    position_lost_ = true;
  }
  if (position_lost_) return make_error(DeviceErrorKind::kPositionLost, "stage", "position lost: home first");
  if (!(feed_mm_per_min > 0.0)) return make_error(DeviceErrorKind::kLimit, "stage", "feed must be positive");
  for (int i = 0; i < 3; ++i) {
    if (target_m(i) < min_m_(i) || target_m(i) > max_m_(i))
      return make_error(DeviceErrorKind::kLimit, "stage", "target outside the travel");
  }
  if (held_) {
    if (stop_ && stop_->load()) {
      operator_release();  // the held move is cancelled, the hold with it
      return make_error(DeviceErrorKind::kInterrupted, "stage", "move abandoned during a feed hold");
    }
    operator_release();
  }
  moves_.push_back({target_m, feed_mm_per_min, relative});
  p_S_m_ = target_m;
  if (on_moved_) on_moved_(p_S_m_);
  return ok();
}

Status FakePositioner::move_to(const core::Vector3& p_S_m, double feed_mm_per_min) {
  return move(p_S_m, feed_mm_per_min, false);
}

Status FakePositioner::start_move_to(const core::Vector3& p_S_m, double feed_mm_per_min) {
  return move(p_S_m, feed_mm_per_min, false);
}

Expected<StageReport> FakePositioner::report() {
  if (auto e = take_failure()) return *e;
  StageReport r;
  r.motion = held_ ? StageReport::Motion::kHeld : StageReport::Motion::kIdle;
  r.p_SO_S = p_S_m_;
  return r;
}

Status FakePositioner::halt() {
  if (auto e = take_failure()) return *e;
  ++halts_;
  return ok();
}

Status FakePositioner::move_by(const core::Vector3& d_S_m, double feed_mm_per_min) {
  return move(p_S_m_ + d_S_m, feed_mm_per_min, true);
}

Status FakePositioner::feed_hold() {
  if (auto e = take_failure()) return *e;
  ++feed_holds_;
  operator_hold();
  return ok();
}

Status FakePositioner::resume() {
  if (auto e = take_failure()) return *e;
  ++resumes_;
  operator_release();
  return ok();
}

Expected<bool> FakePositioner::poll_hold() {
  if (auto e = take_failure()) return *e;
  return held_;
}

void FakePositioner::operator_hold() {
  if (held_) return;
  held_ = true;
  ++holds_seen_;
  if (observer_) observer_->on_hold_changed(true);
}

void FakePositioner::operator_release() {
  if (!held_) return;
  held_ = false;
  if (observer_) observer_->on_hold_changed(false);
}

Status FakePositioner::home() {
  if (auto e = take_failure()) return *e;
  ++homes_;
  position_lost_ = false;
  p_S_m_ = min_m_;
  return ok();
}

Status FakePositioner::unlock() {
  if (auto e = take_failure()) return *e;
  ++unlocks_;
  return ok();
}

Status FakePositioner::emergency_stop() {
  if (auto e = take_failure()) return *e;
  ++emergency_stops_;
  position_lost_ = true;
  return ok();
}

}  // namespace palp::devices

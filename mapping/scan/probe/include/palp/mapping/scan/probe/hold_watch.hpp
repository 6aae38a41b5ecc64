#pragma once
// Feed holds during a scan, as the session sees them: the stage reports a hold and its end
// (the operator's button, or '!' and '~'), the watch times it on the rig's clock, tells the
// session (events log, progress line), and raises a flag once a hold has lasted longer than
// scan.max_hold_s, on which the probe cycle stops as on a stop request. A hold is judged
// when it ends: a scan is never ended while the operator still holds it.

#include <atomic>
#include <functional>
#include <optional>

#include "palp/devices/clock.hpp"
#include "palp/devices/positioner.hpp"

namespace palp::scan {

class HoldWatch final : public devices::HoldObserver {
 public:
  // `held_for_s` is the hold's length when it ends (0 when it begins).
  using Listener = std::function<void(bool held, double held_for_s)>;

  HoldWatch(const devices::Clock& clock, double max_hold_s, Listener listener);

  void on_hold_changed(bool held) override;

  bool held() const { return started_s_.has_value(); }
  // Set once a hold ended after more than max_hold_s.
  const std::atomic<bool>& too_long() const { return too_long_; }
  // The length of the hold that ended last (0 before any).
  double last_hold_s() const { return last_hold_s_; }
  double max_hold_s() const { return max_hold_s_; }

 private:
  const devices::Clock& clock_;
  double max_hold_s_;
  Listener listener_;
  std::optional<double> started_s_;
  double last_hold_s_ = 0.0;
  std::atomic<bool> too_long_{false};
};

}  // namespace palp::scan

#include "palp/mapping/scan/probe/hold_watch.hpp"

#include <chrono>
#include <utility>

namespace palp::scan {
namespace {

double seconds_now(const devices::Clock& clock) { return std::chrono::duration<double>(clock.now()).count(); }

}  // namespace

HoldWatch::HoldWatch(const devices::Clock& clock, double max_hold_s, Listener listener)
    : clock_(clock), max_hold_s_(max_hold_s), listener_(std::move(listener)) {}

void HoldWatch::on_hold_changed(bool held) {
  if (held == this->held()) return;
  if (held) {
    started_s_ = seconds_now(clock_);
    if (listener_) listener_(true, 0.0);
    return;
  }
  last_hold_s_ = seconds_now(clock_) - *started_s_;
  started_s_.reset();
  if (last_hold_s_ > max_hold_s_) too_long_ = true;
  if (listener_) listener_(false, last_hold_s_);
}

}  // namespace palp::scan

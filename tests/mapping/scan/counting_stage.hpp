#pragma once
// A stage for the registration tests: forwards to the simulated one, counts its moves and the
// lateral moves that ended with the tip on the sample (dragged through it), and after a number
// of moves sets a stop request or makes every later move fail with a timeout.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "palp/devices/positioner.hpp"
#include "palp/devices/sim/world.hpp"

namespace palp::scan::testing {

// Forwards to the simulated stage; after `after_moves` moves it sets `stop`, or makes every
// later move fail with a timeout.
class CountingStage final : public devices::Positioner {
 public:
  enum class Then { kStop, kTimeout };
  CountingStage(devices::Positioner& inner, int after_moves, Then then, std::atomic<bool>* stop)
      : inner_(inner), after_(after_moves), then_(then), stop_(stop) {}

  devices::Status connect() override { return inner_.connect(); }
  devices::Expected<core::Vector3> position_m() override { return inner_.position_m(); }
  devices::Status move_to(const core::Vector3& p_S_m, double feed) override {
    if (++moves_ > after_) {
      if (then_ == Then::kTimeout)
        return devices::make_error(devices::DeviceErrorKind::kTimeout, "stage", "no reply (test)");
      stop_->store(true);
    }
    const double moved_xy = (p_S_m.head<2>() - last_target_m_.head<2>()).norm();  // NaN: the first move
    const bool lateral = moved_xy > 1e-9;
    last_target_m_ = p_S_m;
    if (!(moved_xy <= 1e-9)) lateral_targets_mm.emplace_back(p_S_m.x() * 1e3, p_S_m.y() * 1e3);
    auto done = inner_.move_to(p_S_m, feed);
    if (lateral && in_contact && in_contact()) ++lateral_moves_in_contact_;
    return done;
  }
  devices::Status move_by(const core::Vector3& d_S_m, double feed) override {
    return inner_.move_by(d_S_m, feed);
  }
  devices::Status start_move_to(const core::Vector3& p_S_m, double feed) override {
    return inner_.start_move_to(p_S_m, feed);
  }
  devices::Expected<devices::StageReport> report() override { return inner_.report(); }
  devices::Status halt() override { return inner_.halt(); }
  std::pair<core::Vector3, core::Vector3> travel_m() const override { return inner_.travel_m(); }
  core::Vector3 max_rate_mm_per_min() const override { return inner_.max_rate_mm_per_min(); }
  devices::Status feed_hold() override { return inner_.feed_hold(); }
  devices::Status resume() override { return inner_.resume(); }
  devices::Status home() override { return inner_.home(); }
  devices::Status unlock() override { return inner_.unlock(); }
  devices::Status emergency_stop() override { return inner_.emergency_stop(); }
  std::uint64_t holds_seen() const override { return inner_.holds_seen(); }
  devices::Expected<bool> poll_hold() override { return inner_.poll_hold(); }
  void set_hold_observer(devices::HoldObserver* observer) override { inner_.set_hold_observer(observer); }
  void set_stop_request(const std::atomic<bool>* stop) override { inner_.set_stop_request(stop); }
  void set_emergency_request(const std::atomic<bool>* request) override {
    inner_.set_emergency_request(request);
  }
  int moves() const { return moves_; }
  // Lateral moves that ended with the tip touching the sample: it was dragged through it.
  int lateral_moves_in_contact() const { return lateral_moves_in_contact_; }
  std::function<bool()> in_contact;                 // the truth, when set
  std::vector<Eigen::Vector2d> lateral_targets_mm;  // where each lateral move went, stage mm

 private:
  devices::Positioner& inner_;
  int after_;
  Then then_;
  std::atomic<bool>* stop_;
  int moves_ = 0;
  int lateral_moves_in_contact_ = 0;
  core::Vector3 last_target_m_ = core::Vector3::Constant(std::nan(""));
};

// The tilted phantom's true surface gradient at stage (32, 32) mm (dz/dx, dz/dy), from its contact
// heights at points clear of the balls.
inline Eigen::Vector2d true_gradient_at_32_32(const devices::sim::World& world) {
  const auto slope = [&](double x0, double x1, double y0, double y1) {
    return (world.contact_stage_z_mm({x1, y1}) - world.contact_stage_z_mm({x0, y0})) /
           std::hypot(x1 - x0, y1 - y0);
  };
  return {slope(30.0, 35.0, 33.0, 33.0), slope(32.0, 32.0, 30.0, 34.0)};
}

}  // namespace palp::scan::testing

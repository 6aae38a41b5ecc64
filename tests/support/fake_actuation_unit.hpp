#pragma once
// An ActuationUnit test double: ideal backbones that are at q as soon as it is set.
// Records every command; a q outside +-travel_m per backbone is kLimit (refused).

#include <optional>
#include <utility>
#include <vector>

#include "palp/devices/actuation_unit.hpp"

namespace palp::devices {

class FakeActuationUnit final : public ActuationUnit {
 public:
  explicit FakeActuationUnit(double travel_m = 0.025, double default_feed_mm_per_min = 120.0)
      : travel_m_(travel_m), default_feed_mm_per_min_(default_feed_mm_per_min) {}

  Status connect() override {
    ++connects_;
    return ok();
  }
  Expected<core::Vector3> joint_positions_m() override { return q_m_; }
  Status set_joint_positions_m(const core::Vector3& q_m, double feed_mm_per_min) override {
    if (q_m.cwiseAbs().maxCoeff() > travel_m_ || !(feed_mm_per_min > 0.0))
      return make_error(DeviceErrorKind::kLimit, "actuators", "q outside the travel or feed not positive");
    commands_.emplace_back(q_m, feed_mm_per_min);
    q_m_ = q_m;
    return ok();
  }
  double default_feed_mm_per_min() const override { return default_feed_mm_per_min_; }
  Status home() override {
    q_m_.setZero();
    return ok();
  }
  Status emergency_stop() override { return ok(); }

  const core::Vector3& q_m() const { return q_m_; }
  // (q, feed) per successful set_joint_positions_m.
  const std::vector<std::pair<core::Vector3, double>>& commands() const { return commands_; }
  int connects() const { return connects_; }

 private:
  double travel_m_;
  double default_feed_mm_per_min_;
  core::Vector3 q_m_ = core::Vector3::Zero();
  std::vector<std::pair<core::Vector3, double>> commands_;
  int connects_ = 0;
};

}  // namespace palp::devices

#pragma once
// The robot's actuation unit: a second GRBL 1.1 controller whose X, Y, Z axes push and
// pull secondary backbones 1, 2, 3. Axis position = joint displacement q_i = L_i - L in mm
// (Eq. (1)/(33)); this API is in metres.

#include <memory>
#include <string_view>

#include "palp/core/types.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/grbl_controller.hpp"

namespace palp::devices {

struct ActuatorUnitOptions {
  GrblControllerOptions grbl = default_grbl();  // device "actuators", TravelSpan::kCentered
  double default_feed_mm_per_min = 120.0;

  static GrblControllerOptions default_grbl() {
    GrblControllerOptions o;
    o.device = "actuators";
    o.travel_span = TravelSpan::kCentered;  // q_i in [-$13x/2, +$13x/2]
    return o;
  }
};

class ActuatorUnit {
 public:
  ActuatorUnit(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
               ActuatorUnitOptions options = {});

  Status connect() { return grbl_.connect(); }
  // q (m) from the controller's MPos.
  Expected<core::Vector3> joint_positions_m();
  // Moves all three backbones to q (m) together (one G1 line) and waits until done.
  Status set_joint_positions_m(const core::Vector3& q_m, double feed_mm_per_min);
  Status set_joint_positions_m(const core::Vector3& q_m) {
    return set_joint_positions_m(q_m, options_.default_feed_mm_per_min);
  }
  Status home() { return grbl_.home(); }
  Status emergency_stop() { return grbl_.emergency_stop(); }

  GrblController& controller() { return grbl_; }
  const ActuatorUnitOptions& options() const { return options_; }

 private:
  ActuatorUnitOptions options_;
  GrblController grbl_;
};

Expected<std::unique_ptr<ActuatorUnit>> open_actuator_unit(std::string_view uri, ActuatorUnitOptions options = {},
                                                            std::shared_ptr<Clock> clock = nullptr);

}  // namespace palp::devices

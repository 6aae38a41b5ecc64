#pragma once
// The robot's actuation unit as a second GRBL 1.1 controller: the ActuationUnit of this
// rig (actuation_unit.hpp). Its X, Y, Z axes push and pull secondary backbones 1, 2, 3.
// Axis position = joint displacement q_i = L_i - L in mm (Eq. (1)/(33)); this API is in
// metres. controller() exposes the GRBL specifics.

#include <memory>
#include <string_view>

#include "palp/core/types.hpp"
#include "palp/devices/actuation_unit.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/grbl/grbl_controller.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::devices::grbl {

struct GrblActuationUnitOptions {
  GrblControllerOptions grbl = default_grbl();  // device "actuators", TravelSpan::kCentered
  double default_feed_mm_per_min = 120.0;

  static GrblControllerOptions default_grbl() {
    GrblControllerOptions o;
    o.device = "actuators";
    o.travel_span = TravelSpan::kCentered;  // q_i in [-$13x/2, +$13x/2]
    return o;
  }
};

class GrblActuationUnit final : public ActuationUnit {
 public:
  GrblActuationUnit(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                    GrblActuationUnitOptions options = {});

  Status connect() override { return grbl_.connect(); }
  // q (m) from the controller's MPos.
  Expected<core::Vector3> joint_positions_m() override;
  // One G1 line for all three backbones.
  Status set_joint_positions_m(const core::Vector3& q_m, double feed_mm_per_min) override;
  Status set_joint_positions_m(const core::Vector3& q_m) {
    return set_joint_positions_m(q_m, options_.default_feed_mm_per_min);
  }
  double default_feed_mm_per_min() const override { return options_.default_feed_mm_per_min; }
  Status home() override { return grbl_.home(); }
  Status emergency_stop() override { return grbl_.emergency_stop(); }

  GrblController& controller() { return grbl_; }
  const GrblActuationUnitOptions& options() const { return options_; }

 private:
  GrblActuationUnitOptions options_;
  GrblController grbl_;
};

// As open_grbl_stage (grbl_stage.hpp), for device "actuators".
Expected<std::unique_ptr<GrblActuationUnit>> open_grbl_actuation_unit(
    std::string_view uri, GrblActuationUnitOptions options = {},
    const std::shared_ptr<Clock>& clock = nullptr,
    const TransportOpener& opener = default_transport_opener());

}  // namespace palp::devices::grbl

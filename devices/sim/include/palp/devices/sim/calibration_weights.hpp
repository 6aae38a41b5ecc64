#pragma once
// The simulator's hands for the load-cell calibration: hangs the known mass on the asked
// backbone of the simulated world (World::hang_mass), as an operator would on the rig.

#include "palp/devices/operator_io/calibration_weights.hpp"
#include "palp/devices/sim/world.hpp"

namespace palp::devices::sim {

class SimulatedWeights final : public operator_io::CalibrationWeights {
 public:
  explicit SimulatedWeights(World& world) : world_(world) {}  // `world` must outlive this
  Status hang(int channel, double mass_g) override;
  Status remove(int channel) override;

 private:
  World& world_;
};

}  // namespace palp::devices::sim

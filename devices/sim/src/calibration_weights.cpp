#include "palp/devices/sim/calibration_weights.hpp"

namespace palp::devices::sim {

Status SimulatedWeights::hang(int channel, double mass_g) {
  world_.hang_mass(channel, mass_g);
  return ok();
}

Status SimulatedWeights::remove(int channel) {
  world_.hang_mass(channel, 0.0);
  return ok();
}

}  // namespace palp::devices::sim

#pragma once
// The LoadCellOptions a host would configure for a simulator's load-cell board: its A/D range
// (so saturation is seen where it happens), its sample period, a short read timeout.

#include <chrono>

#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/sim/simulator.hpp"

namespace palp::testing {

inline devices::LoadCellOptions sim_load_cell_options(devices::sim::Simulator& sim,
                                                      std::chrono::nanoseconds latency = {}) {
  devices::LoadCellOptions o;
  const int bits = sim.config().world.load_cells.adc_bits;
  o.adc_min = -(1 << (bits - 1));
  o.adc_max = (1 << (bits - 1)) - 1;
  o.sample_period = std::chrono::duration_cast<std::chrono::nanoseconds>(sim.world().load_cell_period());
  o.read_timeout = std::chrono::milliseconds(300);
  o.latency = latency;
  return o;
}

}  // namespace palp::testing

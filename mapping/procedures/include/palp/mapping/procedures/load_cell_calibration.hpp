#pragma once
// The load-cell calibration procedure: for each channel in turn, a tare (the mean counts
// with nothing hung: the offset), then a known mass hung on that backbone (through
// devices::operator_io::CalibrationWeights: the operator, or the simulator), the mean counts under it,
// and the gain grams = (counts - offset) * gain, i.e. gain = mass / (loaded - offset). The
// reading noise is the standard deviation of one reading at the tare, in grams by the new
// gain. Every reading comes through the LoadCells device. Masses are taken off again when
// stopped or failed.

#include <array>
#include <atomic>

#include "palp/devices/clock.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/load_cells.hpp"
#include "palp/devices/operator_io/calibration_weights.hpp"

namespace palp::procedures {

struct LoadCellChannelCalibration {
  double offset_counts = 0.0;     // mean counts, nothing hung
  double loaded_counts = 0.0;     // mean counts with the mass hung
  double gain_g_per_count = 1.0;  // mass / (loaded - offset)
  double noise_g = 0.0;           // std of one reading at the tare, by the new gain
};

struct LoadCellCalibrationResult {
  double mass_g = 0.0;
  int readings = 0;  // averaged per level
  std::array<LoadCellChannelCalibration, 3> channels;
};

struct LoadCellCalibrationOptions {
  double mass_g = 0.0;    // > 0
  int readings = 400;     // per level (tare, loaded), >= 2
  double settle_s = 1.0;  // after hanging or taking off a mass
  const std::atomic<bool>* stop = nullptr;
};

// Throws std::invalid_argument for a mass that is not > 0 or fewer than 2 readings. A stop
// request or an operator who declines ends it with kInterrupted; a channel that does not
// change under the mass by more than 2 counts and 5 standard errors of the reading noise is a
// kProtocol failure naming the channel.
devices::Expected<LoadCellCalibrationResult> run_load_cell_calibration(
    devices::LoadCells& cells, devices::operator_io::CalibrationWeights& weights, devices::Clock& clock,
    const LoadCellCalibrationOptions& options);

}  // namespace palp::procedures

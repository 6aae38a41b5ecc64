#pragma once
// The three load cells behind the actuators and their A/D board: tau (N, compression
// positive, Eq. (13)/(15)) -> grams-force + common-mode pretension + noise + drift -> raw
// counts = round(tau_g / gain + offset), saturated at the signed ADC limits.
//
// Noise is a deterministic function of (seed, channel, sample index k), k = floor(t * rate):
// reading the same sample twice gives the same value, however often anyone asks. Drift is a
// smooth function of time: drift_g * sin(2 pi t / period + phase_i) with seeded phases.

#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "palp/devices/clock.hpp"
#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

enum class LoadCellFault {
  kNone,
  kStuck,      // repeats the counts it had when the fault was injected
  kSaturated,  // reads the ADC's upper limit
};

using Counts = std::array<std::int32_t, 3>;

class LoadCellModel {
 public:
  LoadCellModel(const LoadCellConfig& config, const NoiseConfig& noise);  // validates

  Clock::Duration period() const;                      // 1 / rate
  std::int64_t sample_index(Clock::Duration t) const;  // floor(t * rate)
  Clock::Duration sample_time(std::int64_t k) const;   // k / rate
  // How long before its sample time the force a reading shows acted (load_cells.latency_ms).
  Clock::Duration latency() const;

  // Grams-force the cells see for true actuation forces tau_N at sample k (time t):
  // tau_g + pretension + noise_k + drift(t); no quantisation.
  Eigen::Vector3d measured_grams(const Eigen::Vector3d& tau_N, std::int64_t k, Clock::Duration t) const;
  // Raw counts: quantised, saturated, with faults applied.
  Counts counts(const Eigen::Vector3d& tau_N, std::int64_t k, Clock::Duration t) const;
  // Counts for a force without noise, drift or faults (for tests and tare checks).
  Counts ideal_counts(const Eigen::Vector3d& grams) const;

  std::int32_t adc_min() const;
  std::int32_t adc_max() const;

  // channel 0..2; throws std::out_of_range otherwise. `stuck_value` is recorded by World.
  void set_fault(int channel, LoadCellFault fault, std::int32_t stuck_value);
  LoadCellFault fault(int channel) const;
  void clear_faults();

  const LoadCellConfig& config() const { return config_; }
  const NoiseConfig& noise() const { return noise_; }

 private:
  LoadCellConfig config_;
  NoiseConfig noise_;
  std::array<double, 3> drift_phase_{};
  std::array<LoadCellFault, 3> faults_{LoadCellFault::kNone, LoadCellFault::kNone, LoadCellFault::kNone};
  std::array<std::int32_t, 3> stuck_{};
};

}  // namespace palp::devices::sim

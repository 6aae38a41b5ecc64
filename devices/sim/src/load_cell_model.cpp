#include "palp/devices/sim/load_cell_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "palp/core/notation.hpp"
#include "random.hpp"

namespace palp::devices::sim {

LoadCellModel::LoadCellModel(const LoadCellConfig& config, const NoiseConfig& noise)
    : config_(config), noise_(noise) {
  config_.validate("simulator.load_cells");
  noise_.validate("simulator.noise");
  detail::Rng rng(noise_.seed ^ 0xD81F7ull);
  for (auto& phase : drift_phase_) phase = 2.0 * std::numbers::pi * rng.uniform();
}

Clock::Duration LoadCellModel::period() const {
  return std::chrono::duration_cast<Clock::Duration>(std::chrono::duration<double>(1.0 / config_.rate_hz));
}

std::int64_t LoadCellModel::sample_index(Clock::Duration t) const {
  // Integer arithmetic on the period so that sample_index(sample_time(k)) == k.
  const auto p = period().count();
  return t.count() >= 0 ? t.count() / p : -((-t.count() + p - 1) / p);
}

Clock::Duration LoadCellModel::sample_time(std::int64_t k) const { return period() * k; }

Clock::Duration LoadCellModel::latency() const {
  return std::chrono::duration_cast<Clock::Duration>(
      std::chrono::duration<double, std::milli>(config_.latency_ms));
}

std::int32_t LoadCellModel::adc_min() const { return -(std::int32_t{1} << (config_.adc_bits - 1)); }
std::int32_t LoadCellModel::adc_max() const { return (std::int32_t{1} << (config_.adc_bits - 1)) - 1; }

Eigen::Vector3d LoadCellModel::measured_grams(const Eigen::Vector3d& tau_N, std::int64_t k,
                                              Clock::Duration t) const {
  const double t_s = std::chrono::duration<double>(t).count();
  Eigen::Vector3d g;
  for (int i = 0; i < 3; ++i) {
    // Friction in the actuation plus read-out noise, uniform +-load_cell_g (the paper's +-10 g).
    const double u =
        detail::hashed_uniform(noise_.seed, static_cast<std::uint64_t>(k), static_cast<std::uint64_t>(i));
    const double noise = noise_.load_cell_g * (2.0 * u - 1.0);
    const double drift =
        noise_.drift_g * std::sin(2.0 * std::numbers::pi * t_s / noise_.drift_period_s + drift_phase_[i]);
    g[i] = core::newtons_to_grams(tau_N[i]) + config_.pretension_g + noise + drift;
  }
  return g;
}

Counts LoadCellModel::ideal_counts(const Eigen::Vector3d& grams) const {
  Counts c{};
  for (int i = 0; i < 3; ++i) {
    const double raw = std::round(grams[i] / config_.gain_g_per_count[i] + config_.offset_counts[i]);
    c[i] = static_cast<std::int32_t>(
        std::clamp(raw, static_cast<double>(adc_min()), static_cast<double>(adc_max())));
  }
  return c;
}

Counts LoadCellModel::counts(const Eigen::Vector3d& tau_N, std::int64_t k, Clock::Duration t) const {
  Counts c = ideal_counts(measured_grams(tau_N, k, t));
  for (int i = 0; i < 3; ++i) {
    if (faults_[i] == LoadCellFault::kStuck) c[i] = stuck_[i];
    if (faults_[i] == LoadCellFault::kSaturated) c[i] = adc_max();
  }
  return c;
}

void LoadCellModel::set_fault(int channel, LoadCellFault fault, std::int32_t stuck_value) {
  if (channel < 0 || channel > 2)
    throw std::out_of_range("load cell channel " + std::to_string(channel) + " (0..2)");
  faults_[channel] = fault;
  stuck_[channel] = stuck_value;
}

LoadCellFault LoadCellModel::fault(int channel) const {
  if (channel < 0 || channel > 2)
    throw std::out_of_range("load cell channel " + std::to_string(channel) + " (0..2)");
  return faults_[channel];
}

void LoadCellModel::clear_faults() { faults_.fill(LoadCellFault::kNone); }

}  // namespace palp::devices::sim

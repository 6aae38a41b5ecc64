#include "palp/devices/sim/simulated_operator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "palp/core/notation.hpp"
#include "random.hpp"

namespace palp::devices::sim {

SimulatedOperator::SimulatedOperator(const World& world, Positioner& stage, double sighting_noise_mm,
                                     std::uint64_t seed)
    : world_(world), stage_(stage), noise_mm_(sighting_noise_mm), seed_(seed) {
  if (!std::isfinite(sighting_noise_mm) || sighting_noise_mm < 0.0) {
    throw std::invalid_argument("sighting noise must be >= 0 mm, got " + std::to_string(sighting_noise_mm));
  }
}

Status SimulatedOperator::place_tip_over(const Eigen::Vector2d& p_K_m, int /*index*/, int /*count*/) {
  detail::Rng rng(detail::splitmix64(seed_ ^ 0x5167A7ull) + count_++ * 0x9E3779B97F4A7C15ull);
  const Eigen::Vector2d error_mm(rng.normal(), rng.normal());
  const Eigen::Vector2d target_mm =
      world_.stage_xy_over_sample_mm(core::m_to_mm(p_K_m)) + noise_mm_ * error_mm;
  auto here = stage_.position_m();
  if (!here) return here.error();
  const core::Vector3 target(core::mm_to_m(target_mm.x()), core::mm_to_m(target_mm.y()), here->z());
  const core::Vector3 rates = stage_.max_rate_mm_per_min();
  return stage_.move_to(target, std::min(rates.x(), rates.y()));
}

}  // namespace palp::devices::sim

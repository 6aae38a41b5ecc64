#pragma once
// The simulator's operator for the sample's registration: looks at the sample (knows where
// the simulated phantom lies, the eye's truth), jogs the stage through its driver until the
// tip seems over the mark, with a sighting error of `sighting_noise_mm` standard deviation
// per axis. What the registration fits is the stage position read back through the driver,
// never this truth. Deterministic for a seed: the k-th sighting's error depends only on
// (seed, k).

#include <cstdint>

#include "palp/devices/operator_io/mark_sighter.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/sim/world.hpp"

namespace palp::devices::sim {

inline constexpr double kDefaultSightingNoiseMm = 0.1;

class SimulatedOperator final : public operator_io::MarkSighter {
 public:
  // `world` and `stage` must outlive the operator. Throws std::invalid_argument for a
  // negative or non-finite noise.
  SimulatedOperator(const World& world, Positioner& stage, double sighting_noise_mm = kDefaultSightingNoiseMm,
                    std::uint64_t seed = 1);
  Status place_tip_over(const Eigen::Vector2d& p_K_m, int index, int count) override;

 private:
  const World& world_;
  Positioner& stage_;
  double noise_mm_;
  std::uint64_t seed_;
  std::uint64_t count_ = 0;
};

}  // namespace palp::devices::sim

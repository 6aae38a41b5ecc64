#pragma once
// An emulated optical tracker: measures the TRUE robot's end disk in the simulated world
// (its true parameters, the actuators' actual positions) as a Micron-style tracker would,
// with a random orientation error of `noise_deg` standard deviation about each axis and
// `position_noise_mm` on the tip point. Deterministic for a seed: the k-th measurement's
// error depends only on (seed, k).

#include <cstdint>

#include "palp/devices/sim/world.hpp"
#include "palp/devices/tip_tracker.hpp"

namespace palp::devices::sim {

inline constexpr double kDefaultTrackerNoiseDeg = 0.2;

class OpticalTracker final : public TipTracker {
 public:
  // `world` must outlive the tracker. Throws std::invalid_argument for a negative or
  // non-finite noise.
  OpticalTracker(const World& world, double noise_deg = kDefaultTrackerNoiseDeg, std::uint64_t seed = 1,
                 double position_noise_mm = 0.05);
  Expected<TrackedPose> measure() override;

 private:
  const World& world_;
  double noise_rad_;
  double position_noise_m_;
  std::uint64_t seed_;
  std::uint64_t count_ = 0;
};

}  // namespace palp::devices::sim

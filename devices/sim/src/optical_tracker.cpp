#include "palp/devices/sim/optical_tracker.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "random.hpp"

namespace palp::devices::sim {

OpticalTracker::OpticalTracker(const World& world, double noise_deg, std::uint64_t seed,
                               double position_noise_mm)
    : world_(world),
      noise_rad_(core::deg_to_rad(noise_deg)),
      position_noise_m_(core::mm_to_m(position_noise_mm)),
      seed_(seed) {
  if (!std::isfinite(noise_deg) || noise_deg < 0.0) {
    throw std::invalid_argument("tracker noise must be >= 0 deg, got " + std::to_string(noise_deg));
  }
  if (!std::isfinite(position_noise_mm) || position_noise_mm < 0.0) {
    throw std::invalid_argument("tracker position noise must be >= 0 mm, got " +
                                std::to_string(position_noise_mm));
  }
}

Expected<TrackedPose> OpticalTracker::measure() {
  const core::Configuration psi = world_.psi();  // where the true robot is
  const core::TipPose truth = core::tip_pose(world_.robot().parameters(), psi);
  detail::Rng rng(detail::splitmix64(seed_ ^ 0x7AC3E5ull) + count_++ * 0x9E3779B97F4A7C15ull);
  const core::Vector3 w(rng.normal(), rng.normal(), rng.normal());
  const core::Vector3 dp(rng.normal(), rng.normal(), rng.normal());
  TrackedPose pose;
  const core::Vector3 rotation = noise_rad_ * w;
  const double angle = rotation.norm();
  const core::Matrix3 error =
      angle > 0.0 ? Eigen::AngleAxisd(angle, rotation / angle).toRotationMatrix() : core::Matrix3::Identity();
  pose.R_BE = error * truth.R_BE;
  pose.p_BT_B = truth.p_BT_B + position_noise_m_ * dp;
  return pose;
}

}  // namespace palp::devices::sim

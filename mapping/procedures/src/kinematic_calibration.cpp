#include "palp/mapping/procedures/kinematic_calibration.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"

namespace palp::procedures {
namespace {

devices::DeviceError interrupted() {
  return devices::make_error(devices::DeviceErrorKind::kInterrupted, "calibration",
                             "kinematic calibration stopped; nothing stored");
}

}  // namespace

TrackerAngleReader::TrackerAngleReader(devices::TipTracker& tracker, int measurements)
    : tracker_(tracker), measurements_(measurements) {
  if (measurements < 1) throw std::invalid_argument("tracker measurements per pose must be >= 1");
}

devices::Expected<double> TrackerAngleReader::actual_theta_L_rad(const core::Configuration&, int, int) {
  double sum = 0.0;
  for (int i = 0; i < measurements_; ++i) {
    auto pose = tracker_.measure();
    if (!pose) return pose.error();
    sum += core::theta_L_from_end_disk(pose->R_BE);
  }
  return sum / measurements_;
}

std::vector<core::Configuration> default_kinematic_poses(double theta_l_min_rad, int steps,
                                                         const std::vector<double>& deltas_rad) {
  if (steps < 8)
    throw std::invalid_argument("kinematic calibration: at least 8 steps of theta_L, got " +
                                std::to_string(steps));
  if (deltas_rad.empty()) throw std::invalid_argument("kinematic calibration: at least one delta");
  if (!(theta_l_min_rad >= 0.0 && theta_l_min_rad < core::kTheta0)) {
    throw std::invalid_argument("kinematic calibration: theta_l_min must be in [0, 90) deg, got " +
                                std::to_string(core::rad_to_deg(theta_l_min_rad)));
  }
  std::vector<core::Configuration> poses{{core::kTheta0, 0.0}};
  for (double delta : deltas_rad) {
    for (int k = 1; k <= steps; ++k) {
      const double theta = core::kTheta0 - (core::kTheta0 - theta_l_min_rad) * k / steps;
      poses.push_back({theta, delta});
    }
  }
  return poses;
}

KinematicCalibrationResult fit_kinematic_points(std::vector<KinematicPoint> points) {
  std::vector<double> desired, actual;
  for (const auto& p : points) {
    desired.push_back(p.desired_rad);
    actual.push_back(p.actual_rad);
  }
  KinematicCalibrationResult result;
  result.fit = core::fit_kinematic_calibration(desired, actual);  // Eq. (32)
  result.warnings = core::kinematic_fit_warnings(result.fit);
  result.points = std::move(points);
  return result;
}

devices::Expected<KinematicCalibrationResult> run_kinematic_calibration(
    devices::Robot& robot, devices::Clock& clock, devices::operator_io::AngleReader& reader,
    KinematicCalibrationOptions options) {
  // Commands by Eq. (1): the calibration measures what the nominal model does.
  core::RobotParameters nominal = robot.parameters();
  nominal.kappa = 1.0;
  nominal.theta_c_rad = 0.0;
  if (options.poses.empty()) options.poses = default_kinematic_poses(nominal.theta_L_min_rad);
  for (const auto& psi : options.poses) core::validate_configuration(nominal, psi);  // before any move
  const double feed =
      options.feed_mm_per_min > 0.0 ? options.feed_mm_per_min : robot.actuators().default_feed_mm_per_min();

  std::vector<KinematicPoint> points;
  std::optional<devices::DeviceError> failure;
  const int count = static_cast<int>(options.poses.size());
  for (int i = 0; i < count && !failure; ++i) {
    if (rig::detail::stop_requested(options.stop)) {
      failure = interrupted();
      break;
    }
    const core::Configuration& psi = options.poses[static_cast<std::size_t>(i)];
    auto moved = robot.actuators().set_joint_positions_m(core::joint_positions(nominal, psi), feed);
    if (!moved) {
      failure = moved.error();
      break;
    }
    if (!rig::detail::wait_unless_stopped(clock, options.settle_s,
                                          [&] { return rig::detail::stop_requested(options.stop); })) {
      failure = interrupted();
      break;
    }
    auto actual = reader.actual_theta_L_rad(psi, i, count);
    if (!actual) {
      failure = actual.error();
      break;
    }
    points.push_back({psi.theta_L_rad, psi.delta_rad, *actual});
  }
  // Straight again, whatever happened.
  auto home = robot.actuators().set_joint_positions_m(core::Vector3::Zero(), feed);
  if (failure) return *failure;
  if (!home) return home.error();
  return fit_kinematic_points(std::move(points));
}

}  // namespace palp::procedures

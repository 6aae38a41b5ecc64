#pragma once
// The kinematic calibration procedure (Section III-B): the robot is driven through a plan
// of configurations by the NOMINAL inverse kinematics (Eq. (1), kappa = 1, theta_c = 0,
// whatever the configured calibration), the actual theta_L of each pose is read from an
// AngleReader (a tracker, the operator), and Eq. (32) is fitted (core::fit_kinematic_
// calibration). The robot ends straight (q = 0), also when stopped or failed.

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "palp/core/kinematic_calibration.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/operator_io/angle_reader.hpp"
#include "palp/devices/robot.hpp"
#include "palp/devices/tip_tracker.hpp"

namespace palp::procedures {

// Reads theta_L from a tip tracker: the mean of `measurements` poses of the end disk
// (core::theta_L_from_end_disk).
class TrackerAngleReader final : public devices::operator_io::AngleReader {
 public:
  explicit TrackerAngleReader(devices::TipTracker& tracker, int measurements = 5);
  devices::Expected<double> actual_theta_L_rad(const core::Configuration& desired, int index,
                                               int count) override;

 private:
  devices::TipTracker& tracker_;
  int measurements_;
};

// The default plan: theta_L from 90 deg (straight, once) down to theta_l_min_rad in `steps`
// equal steps (at least 8) at each of `deltas_rad`. Throws std::invalid_argument for fewer
// than 8 steps, no delta, or theta_l_min outside [0, 90) deg.
std::vector<core::Configuration> default_kinematic_poses(double theta_l_min_rad, int steps = 9,
                                                         const std::vector<double>& deltas_rad = {
                                                             0.0, 2.0943951023931953, 4.1887902047863905});

struct KinematicPoint {
  double desired_rad = 0.0;  // theta_L commanded by Eq. (1)
  double delta_rad = 0.0;
  double actual_rad = 0.0;  // measured
};

struct KinematicCalibrationResult {
  std::vector<KinematicPoint> points;
  core::KinematicFit fit;
  std::vector<std::string> warnings;  // core::kinematic_fit_warnings
};

struct KinematicCalibrationOptions {
  std::vector<core::Configuration> poses;   // default_kinematic_poses when empty
  double feed_mm_per_min = 0.0;             // 0: the actuators' default
  double settle_s = 0.5;                    // wait at each pose before reading it
  const std::atomic<bool>* stop = nullptr;  // checked between and within poses
};

// Fits Eq. (32) to measured points (no device): the fit and its warnings. Throws
// std::invalid_argument when the points cannot be fitted (core::fit_kinematic_calibration).
KinematicCalibrationResult fit_kinematic_points(std::vector<KinematicPoint> points);

// Drives the robot through the plan and fits. A stop request or an operator who stops ends
// it with DeviceErrorKind::kInterrupted; device failures come back as the error. The robot
// is driven straight at the end in every case (a failure there is reported if nothing
// failed before).
devices::Expected<KinematicCalibrationResult> run_kinematic_calibration(
    devices::Robot& robot, devices::Clock& clock, devices::operator_io::AngleReader& reader,
    KinematicCalibrationOptions options);

}  // namespace palp::procedures

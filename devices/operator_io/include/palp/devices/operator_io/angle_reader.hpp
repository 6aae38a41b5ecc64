#pragma once
// Where the actual theta_L of a pose comes from in the kinematic calibration
// (mapping/scan/kinematic_calibration.hpp): the operator typing what they measured
// (operator_prompts.hpp), or a tip tracker read by the calibration itself. Here, below the
// procedure, so that the operator's side of it is a device like the others.
//
// Threading: not thread-safe; one owner calls it.

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"

namespace palp::devices::operator_io {

// kInterrupted: the operator stopped.
class AngleReader {
 public:
  virtual ~AngleReader() = default;
  // The actual theta_L (rad) of the robot standing at pose `index` (0-based) of `count`,
  // commanded to `desired`.
  virtual Expected<double> actual_theta_L_rad(const core::Configuration& desired, int index, int count) = 0;
};

}  // namespace palp::devices::operator_io

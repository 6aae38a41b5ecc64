#pragma once
// The tip-tracking capability: an optical tracker (or a camera) that measures the pose of a
// marker on the robot's end disk, registered to the robot's base frame B. The kinematic
// calibration measures the actual theta_L through it (core::theta_L_from_end_disk). On a
// real rig the operator usually supplies these measurements instead (a CSV file or a
// prompt); the simulator has an emulated tracker (sim/optical_tracker.hpp).
//
// Threading: not thread-safe; one owner calls it.

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"

namespace palp::devices {

struct TrackedPose {
  core::Matrix3 R_BE = core::Matrix3::Identity();  // end disk orientation in B
  core::Vector3 p_BT_B = core::Vector3::Zero();    // tip point T in B (m)
};

class TipTracker {
 public:
  virtual ~TipTracker() = default;
  // One measurement of the end disk as it is now (the robot standing still).
  virtual Expected<TrackedPose> measure() = 0;
};

}  // namespace palp::devices

#pragma once
// The XYZ stage capability: what a scan needs of the stage carrying the sample, whatever
// controller family drives it. Positions are p_SO_S in the stage frame S
// (core/notation.hpp), in metres; feeds keep their unit suffix (mm/min), as controllers
// and scan configurations state them. GrblStage (grbl_stage.hpp) implements it for GRBL 1.1.
//
// Device failures come back as Expected/Status (device_error.hpp): kLimit for a target
// outside travel_m() or a feed that is not positive (refused before anything moves),
// kPositionLost after an emergency stop until homed, kTimeout, kDisconnected, ...
//
// Threading: not thread-safe; one owner calls it.

#include <utility>

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"

namespace palp::devices {

class Positioner {
 public:
  virtual ~Positioner() = default;

  // Brings the controller to a state that accepts motion (the implementation's boot
  // policy decides what to do with a controller locked in alarm).
  virtual Status connect() = 0;
  // p_SO_S: the stage's position in metres.
  virtual Expected<core::Vector3> position_m() = 0;
  // Absolute move of all three axes to p_S_m (metres, frame S); waits until done.
  virtual Status move_to(const core::Vector3& p_S_m, double feed_mm_per_min) = 0;
  // Relative move by d_S_m (metres); axes with a zero component do not move. Waits until done.
  virtual Status move_by(const core::Vector3& d_S_m, double feed_mm_per_min) = 0;
  // Reachable range per axis in metres: {min, max}.
  virtual std::pair<core::Vector3, core::Vector3> travel_m() const = 0;
  // Fastest feed per axis (X, Y, Z) in mm/min; a faster request is capped to it.
  virtual core::Vector3 max_rate_mm_per_min() const = 0;

  // Pauses motion in progress (decelerating, position kept) and continues it.
  virtual Status feed_hold() = 0;
  virtual Status resume() = 0;
  // Runs the homing cycle; re-establishes a lost position.
  virtual Status home() = 0;
  // Leaves an alarm state; the position is trusted as it is.
  virtual Status unlock() = 0;
  // Stops at once; the position is lost until home().
  virtual Status emergency_stop() = 0;
};

}  // namespace palp::devices

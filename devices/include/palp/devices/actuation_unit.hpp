#pragma once
// The backbone actuation capability: what the robot needs of the unit that pushes and
// pulls secondary backbones 1, 2, 3, whatever controller family drives it. Joint
// displacement q_i = L_i - L (Eq. (1)/(33)), in metres; feeds keep their unit suffix
// (mm/min). GrblActuationUnit (grbl_actuation_unit.hpp) implements it for GRBL 1.1.
//
// Device failures come back as Expected/Status (device_error.hpp); a q outside the unit's
// travel is kLimit, refused before anything moves.
//
// Threading: not thread-safe; one owner calls it.

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"

namespace palp::devices {

class ActuationUnit {
 public:
  virtual ~ActuationUnit() = default;

  virtual Status connect() = 0;
  // q (m) as measured.
  virtual Expected<core::Vector3> joint_positions_m() = 0;
  // Moves all three backbones to q (m) together and waits until done.
  virtual Status set_joint_positions_m(const core::Vector3& q_m, double feed_mm_per_min) = 0;
  // The feed used when the caller names none.
  virtual double default_feed_mm_per_min() const = 0;
  virtual Status home() = 0;
  // Stops at once; q is lost until home().
  virtual Status emergency_stop() = 0;
};

}  // namespace palp::devices

#pragma once
// Whoever puts the robot's tip over a mark of the sample for its registration: the operator
// jogging the stage and sighting the mark by eye, or the simulator's operator
// (sim/simulated_operator.hpp). Once place_tip_over returns, the registration reads the
// stage position through the stage's driver: where the tip is over the mark is what the
// stage says, not what the sighter believes.
//
// Threading: not thread-safe; one owner calls it.

#include <Eigen/Core>

#include "palp/devices/device_error.hpp"

namespace palp::devices::operator_io {

class MarkSighter {
 public:
  virtual ~MarkSighter() = default;
  // Brings the tip over the mark at p_K_m (sample coordinates, m), mark `index` (0-based)
  // of `count`. kInterrupted: the operator or a stop signal ended the registration.
  virtual Status place_tip_over(const Eigen::Vector2d& p_K_m, int index, int count) = 0;
};

}  // namespace palp::devices::operator_io

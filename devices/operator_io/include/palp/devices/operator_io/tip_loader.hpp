#pragma once
// The tip-load capability: something that hangs a known pure force on the robot's tip, as
// the calibrated weights on a pulley of the paper's Experiment I. The force is parallel to
// the XY-plane of the base frame B, along (cos direction, sin direction, 0). Implemented by
// the pulley driver (pulley_loader.hpp) for a rig that hangs the weights on command (the
// simulator's), and by an operator who hangs them by hand (operator_tip_loader.hpp).
//
// Threading: not thread-safe; one owner calls it.

#include "palp/devices/device_error.hpp"

namespace palp::devices::operator_io {

class TipLoader {
 public:
  virtual ~TipLoader() = default;

  // `mass_g` grams in total hang on the tip (the weights already hanging included), pulling
  // along `direction_rad` from B's x axis. Returns once they hang.
  virtual Status apply(double mass_g, double direction_rad) = 0;
  // Takes every weight off; returns once nothing hangs on the tip.
  virtual Status remove() = 0;
};

}  // namespace palp::devices::operator_io

#pragma once
// Known masses hung on a backbone for the load-cell calibration: on a real rig the operator
// hangs them and confirms; on the simulator the simulator does (sim/calibration_weights.hpp).
// The procedure asks for each one as it would ask an operator, and measures the result
// through the load cells only.
//
// Threading: not thread-safe; one owner calls it.

#include "palp/devices/device_error.hpp"

namespace palp::devices::operator_io {

class CalibrationWeights {
 public:
  virtual ~CalibrationWeights() = default;
  // Hangs `mass_g` grams on backbone `channel` (0..2) and returns once it hangs (the
  // operator confirmed). kInterrupted when the operator declines or a stop was requested.
  virtual Status hang(int channel, double mass_g) = 0;
  // Takes the mass off backbone `channel` again (unloads what it can; also after a failure).
  virtual Status remove(int channel) = 0;
};

}  // namespace palp::devices::operator_io

#pragma once
// The operator at a terminal, for the calibrations: typing each measured angle, and hanging
// each known mass. Only used when standard input is a terminal (or, for the masses, when
// --yes says the operator hangs them without confirming each). "q", end of input or a stop
// signal ends the procedure (kInterrupted).

#include <atomic>
#include <istream>
#include <ostream>

#include "palp/devices/operator_io/angle_reader.hpp"
#include "palp/devices/operator_io/calibration_weights.hpp"
#include "palp/devices/operator_io/mark_sighter.hpp"
#include "palp/devices/positioner.hpp"

namespace palp::devices::operator_io {

bool stdin_is_terminal();

class PromptAngleReader final : public AngleReader {
 public:
  PromptAngleReader(std::istream& in, std::ostream& out, const std::atomic<bool>& stop)
      : in_(in), out_(out), stop_(stop) {}
  devices::Expected<double> actual_theta_L_rad(const core::Configuration& desired, int index,
                                               int count) override;

 private:
  std::istream& in_;
  std::ostream& out_;
  const std::atomic<bool>& stop_;
};

// Asks the operator to hang (and take off) the mass on each backbone; with `confirm` false
// (--yes) it only says so and goes on after the settling time.
class OperatorWeights final : public CalibrationWeights {
 public:
  OperatorWeights(std::istream& in, std::ostream& out, const std::atomic<bool>& stop, bool confirm)
      : in_(in), out_(out), stop_(stop), confirm_(confirm) {}
  devices::Status hang(int channel, double mass_g) override;
  devices::Status remove(int channel) override;

 private:
  devices::Status confirmed(const std::string& request);
  std::istream& in_;
  std::ostream& out_;
  const std::atomic<bool>& stop_;
  bool confirm_;
};

// The operator sighting a mark for the registration: asked to bring the tip over each mark,
// jogging the stage from the prompt ("x 1.5", "y -0.2": mm through the stage's driver, at
// the travel feed) until the mark is under the tip, then Enter.
class PromptMarkSighter final : public MarkSighter {
 public:
  PromptMarkSighter(std::istream& in, std::ostream& out, const std::atomic<bool>& stop,
                    devices::Positioner& stage)
      : in_(in), out_(out), stop_(stop), stage_(stage) {}
  devices::Status place_tip_over(const Eigen::Vector2d& p_K_m, int index, int count) override;

 private:
  std::istream& in_;
  std::ostream& out_;
  const std::atomic<bool>& stop_;
  devices::Positioner& stage_;
};

}  // namespace palp::devices::operator_io

#pragma once
// The continuum robot as one device: the actuation unit sets psi through core's
// calibrated inverse kinematics (Eq. (1)-(2), (33)); the load cells give tau (Eq. (13)/(15)).
// Built on the capability interfaces only; device_factory.hpp opens the rig's drivers.

#include <atomic>
#include <memory>
#include <optional>

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/actuation_unit.hpp"
#include "palp/devices/load_cells.hpp"

namespace palp::devices {

struct TauReading {
  int samples = 0;
  core::Vector3 tau_N = core::Vector3::Zero();  // mean actuation forces
  core::Vector3 std_N = core::Vector3::Zero();  // their sample standard deviation
  core::Vector3 tau_g = core::Vector3::Zero();  // the same in grams-force (display)
  core::Vector3 std_g = core::Vector3::Zero();
};

class Robot {
 public:
  // Throws invalid_argument (from RobotParameters::validate) for bad parameters.
  Robot(std::unique_ptr<ActuationUnit> actuators, std::unique_ptr<LoadCells> load_cells,
        core::RobotParameters params);

  // Connects both devices (actuators first).
  Status connect();
  // q = core::joint_positions(params, psi), moves the actuators, waits until done.
  // Throws invalid_argument for a psi outside the robot's range (validate_configuration).
  Status set_configuration(const core::Configuration& psi, double feed_mm_per_min);
  Status set_configuration(const core::Configuration& psi);  // the actuators' default feed
  // psi from the measured q (core::configuration_from_joints).
  Expected<core::Configuration> configuration();
  // The last psi commanded successfully, if any.
  const std::optional<core::Configuration>& commanded() const { return commanded_; }
  // Mean and std of N fresh load-cell readings.
  Expected<TauReading> read_tau(int n);
  // Zeroes the load cells (N fresh readings).
  Status tare(int n);
  // While *stop is true, read_tau() and tare() end mid-average with kInterrupted (LoadCells).
  void set_stop_request(const std::atomic<bool>* stop) { load_cells_->set_stop_request(stop); }

  const core::RobotParameters& parameters() const { return params_; }
  ActuationUnit& actuators() { return *actuators_; }
  LoadCells& load_cells() { return *load_cells_; }

 private:
  std::unique_ptr<ActuationUnit> actuators_;
  std::unique_ptr<LoadCells> load_cells_;
  core::RobotParameters params_;
  std::optional<core::Configuration> commanded_;
};

}  // namespace palp::devices

#include "palp/devices/robot.hpp"

#include <stdexcept>

#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"

namespace palp::devices {

Robot::Robot(std::unique_ptr<ActuationUnit> actuators, std::unique_ptr<LoadCells> load_cells,
             core::RobotParameters params)
    : actuators_(std::move(actuators)), load_cells_(std::move(load_cells)), params_(params) {
  if (!actuators_ || !load_cells_) throw std::logic_error("Robot: actuators and load cells are required");
  params_.validate();
}

Status Robot::connect() {
  if (auto a = actuators_->connect(); !a) return a;
  return load_cells_->connect();
}

Status Robot::set_configuration(const core::Configuration& psi, double feed_mm_per_min) {
  core::validate_configuration(params_, psi);
  const core::Vector3 q_m = core::joint_positions(params_, psi);  // calibrated IK, Eqs. (1)-(2), (33)
  auto s = actuators_->set_joint_positions_m(q_m, feed_mm_per_min);
  if (!s) return s;
  commanded_ = psi;
  return ok();
}

Status Robot::set_configuration(const core::Configuration& psi) {
  return set_configuration(psi, actuators_->default_feed_mm_per_min());
}

Expected<core::Configuration> Robot::configuration() {
  auto q = actuators_->joint_positions_m();
  if (!q) return q.error();
  return core::configuration_from_joints(params_, *q);  // Eqs. (3)-(4), calibration (33) inverted
}

Expected<TauReading> Robot::read_tau(int n) {
  auto a = load_cells_->average(n);
  if (!a) return a.error();
  TauReading r;
  r.samples = a->samples;
  r.tau_g = a->mean_g;
  r.std_g = a->std_g;
  r.tau_N = a->mean_n();  // tau_i of Eq. (13)/(15), compression positive
  r.std_N = a->std_n();
  return r;
}

Status Robot::tare(int n) { return load_cells_->tare(n); }

}  // namespace palp::devices

#pragma once
// The continuum robot as the world sees it: its configuration psi follows from the
// actuator positions q through core::configuration_from_joints, its tip point T is the
// centre of a rigid sphere (radius robot.tip_radius_mm), and its base frame B is fixed in
// the world with the stage frame S at X_BS (robot.mount). Actuation forces from Eq. (15).
// SI units.

#include <Eigen/Geometry>

#include "palp/core/kinematics.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

// R = Rz(yaw) Ry(pitch) Rx(roll), angles in degrees [roll, pitch, yaw].
Eigen::Matrix3d rotation_from_rpy_deg(const Array3& rpy_deg);

class RobotModel {
 public:
  explicit RobotModel(const RobotConfig& config);  // validates

  const core::RobotParameters& parameters() const { return params_; }
  const Eigen::Isometry3d& X_BS() const { return X_BS_; }  // stage frame in base frame
  Eigen::Isometry3d X_SB() const { return X_BS_.inverse(); }
  double tip_radius_m() const { return tip_radius_m_; }

  core::Configuration configuration(const Eigen::Vector3d& q_m) const;  // core::configuration_from_joints
  Eigen::Vector3d p_BT_B(const Eigen::Vector3d& q_m) const;             // core::tip_pose
  Eigen::Vector3d p_ST_S(const Eigen::Vector3d& q_m) const;             // tip in the stage frame
  // Actuation forces (N) holding psi under the tip wrench, Eq. (15) (no pretension/noise).
  Eigen::Vector3d actuation_forces_n(const core::Configuration& psi, const core::Vector6& W_T_B) const;

 private:
  core::RobotParameters params_;
  Eigen::Isometry3d X_BS_ = Eigen::Isometry3d::Identity();
  double tip_radius_m_ = 0.0015;
};

}  // namespace palp::devices::sim

#include "palp/devices/sim/robot_model.hpp"

#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"

namespace palp::devices::sim {

Eigen::Matrix3d rotation_from_rpy_deg(const Array3& rpy_deg) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(core::deg_to_rad(rpy_deg[2]), Vector3d::UnitZ()) *
          AngleAxisd(core::deg_to_rad(rpy_deg[1]), Vector3d::UnitY()) *
          AngleAxisd(core::deg_to_rad(rpy_deg[0]), Vector3d::UnitX()))
      .toRotationMatrix();
}

RobotModel::RobotModel(const RobotConfig& config) {
  config.validate("simulator.robot");
  params_ = config.parameters();
  params_.validate();
  tip_radius_m_ = core::mm_to_m(config.tip_radius_mm);
  X_BS_.linear() = rotation_from_rpy_deg(config.mount.rpy_deg);
  X_BS_.translation() = core::mm_to_m(Eigen::Vector3d(
      config.mount.translation_mm[0], config.mount.translation_mm[1], config.mount.translation_mm[2]));
}

core::Configuration RobotModel::configuration(const Eigen::Vector3d& q_m) const {
  return core::configuration_from_joints(params_, q_m);
}

Eigen::Vector3d RobotModel::p_BT_B(const Eigen::Vector3d& q_m) const {
  return core::tip_pose(params_, configuration(q_m)).p_BT_B;
}

Eigen::Vector3d RobotModel::p_ST_S(const Eigen::Vector3d& q_m) const { return X_BS_.inverse() * p_BT_B(q_m); }

Eigen::Vector3d RobotModel::actuation_forces_n(const core::Configuration& psi,
                                               const core::Vector6& W_T_B) const {
  return core::actuation_forces(params_, psi, W_T_B);  // Eq. (15)
}

}  // namespace palp::devices::sim

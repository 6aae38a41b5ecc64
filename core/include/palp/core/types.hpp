#pragma once
// Fixed-size Eigen types shared by the model.

#include <Eigen/Core>

namespace palp::core {

using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix2 = Eigen::Matrix2d;
using Matrix3 = Eigen::Matrix3d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Matrix32 = Eigen::Matrix<double, 3, 2>;
using Matrix62 = Eigen::Matrix<double, 6, 2>;
using Matrix64 = Eigen::Matrix<double, 6, 4>;

// psi = [theta_L, delta]^T, the robot's configuration (Section II-B).
struct Configuration {
  double theta_L_rad = 0.0;  // tangent angle at the end disk; straight at kTheta0
  double delta_rad = 0.0;    // angle of the bending plane, Fig. 2

  Vector2 as_vector() const { return {theta_L_rad, delta_rad}; }
  static Configuration from_vector(const Vector2& psi) { return {psi(0), psi(1)}; }
};

}  // namespace palp::core

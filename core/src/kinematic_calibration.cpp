#include "palp/core/kinematic_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/QR>

#include "palp/core/notation.hpp"

namespace palp::core {

KinematicFit fit_kinematic_calibration(const std::vector<double>& desired_rad,
                                       const std::vector<double>& actual_rad) {
  if (desired_rad.size() != actual_rad.size()) {
    std::ostringstream msg;
    msg << "kinematic calibration: " << desired_rad.size() << " desired angles but " << actual_rad.size()
        << " measured ones";
    throw std::invalid_argument(msg.str());
  }
  const auto n = static_cast<Eigen::Index>(desired_rad.size());
  if (n < 3) {
    throw std::invalid_argument("kinematic calibration: needs at least 3 poses, got " + std::to_string(n));
  }
  Eigen::Matrix<double, Eigen::Dynamic, 2> A(n, 2);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d = desired_rad[static_cast<std::size_t>(i)];
    const double a = actual_rad[static_cast<std::size_t>(i)];
    if (!std::isfinite(d) || !std::isfinite(a)) {
      std::ostringstream msg;
      msg << "kinematic calibration: pose " << i + 1 << " is not finite (desired " << d << ", actual " << a
          << ")";
      throw std::invalid_argument(msg.str());
    }
    A(i, 0) = d;
    A(i, 1) = 1.0;
    y(i) = a;
  }
  const double span = A.col(0).maxCoeff() - A.col(0).minCoeff();
  if (span < deg_to_rad(1.0)) {
    std::ostringstream msg;
    msg << "kinematic calibration: the desired angles span " << rad_to_deg(span)
        << " deg; at least 1 deg is needed to fit a slope";
    throw std::invalid_argument(msg.str());
  }
  // actual = a desired + b, Eq. (32) solved for the actual angle; QR rather than the normal
  // equations, since the desired angles (about 1.5 rad) and the ones column are far from
  // orthogonal.
  const Vector2 ab = A.colPivHouseholderQr().solve(y);
  const Eigen::VectorXd residual = y - A * ab;
  KinematicFit fit;
  fit.points = static_cast<int>(n);
  fit.kappa = 1.0 / ab(0);          // Eq. (32): slope 1 / kappa
  fit.theta_c_rad = ab(1) / ab(0);  // Eq. (32): intercept theta_c / kappa
  fit.rms_rad = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  const double total = (y.array() - y.mean()).square().sum();
  fit.r_squared = total > 0.0 ? 1.0 - residual.squaredNorm() / total : 0.0;
  return fit;
}

std::vector<std::string> kinematic_fit_warnings(const KinematicFit& fit) {
  std::vector<std::string> out;
  std::ostringstream s;
  if (fit.r_squared < 0.995) {
    s << "poor fit: R^2 " << fit.r_squared << " is below 0.995 (check the measurements)";
    out.push_back(s.str());
    s.str("");
  }
  if (rad_to_deg(fit.rms_rad) > 1.0) {
    s << "poor fit: residual RMS " << rad_to_deg(fit.rms_rad) << " deg is above 1 deg";
    out.push_back(s.str());
    s.str("");
  }
  if (!(fit.kappa >= 0.8 && fit.kappa <= 1.5)) {
    s << "implausible kappa " << fit.kappa << " (expected within [0.8, 1.5]; the paper's rig: 1.169)";
    out.push_back(s.str());
    s.str("");
  }
  if (!(std::abs(rad_to_deg(fit.theta_c_rad)) <= 30.0)) {
    s << "implausible theta_c " << rad_to_deg(fit.theta_c_rad)
      << " deg (expected within +-30 deg; the paper's rig: 15.21)";
    out.push_back(s.str());
  }
  return out;
}

double theta_L_from_end_disk(const Matrix3& R_BE) {
  const double c = std::clamp(R_BE(2, 2), -1.0, 1.0);  // z_E . z_B = cos(theta_0 - theta_L)
  return kTheta0 - std::acos(c);
}

}  // namespace palp::core

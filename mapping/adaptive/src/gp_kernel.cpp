#include "palp/mapping/adaptive/gp_kernel.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace palp::adaptive {

namespace {

const double kSqrt5 = std::sqrt(5.0);

void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("GpKernel: ") + name + " must be finite and > 0, got " +
                                std::to_string(value));
  }
}

}  // namespace

std::string_view to_string(KernelType type) {
  switch (type) {
    case KernelType::squared_exponential: return "squared_exponential";
    case KernelType::matern52: return "matern52";
  }
  return "unknown";
}

KernelType kernel_type_from_string(std::string_view name) {
  if (name == "squared_exponential") {
    return KernelType::squared_exponential;
  }
  if (name == "matern52") {
    return KernelType::matern52;
  }
  throw std::invalid_argument("unknown GP kernel '" + std::string(name) +
                              "' (expected squared_exponential or matern52)");
}

GpKernel::GpKernel(KernelType type, double length_scale_x_m, double length_scale_y_m, double signal_variance)
    : type_(type),
      length_scale_x_m_(length_scale_x_m),
      length_scale_y_m_(length_scale_y_m),
      signal_variance_(signal_variance) {
  require_positive(length_scale_x_m, "length_scale_x_m");
  require_positive(length_scale_y_m, "length_scale_y_m");
  require_positive(signal_variance, "signal_variance");
}

double GpKernel::operator()(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m) const {
  return derivatives(a_m.x() - b_m.x(), a_m.y() - b_m.y()).value;
}

GpKernel::Derivatives GpKernel::derivatives(double dx_m, double dy_m) const {
  const double qx = (dx_m / length_scale_x_m_) * (dx_m / length_scale_x_m_);
  const double qy = (dy_m / length_scale_y_m_) * (dy_m / length_scale_y_m_);
  const double q = qx + qy;
  Derivatives d;
  // dq / d log l_x = -2 qx, so dk / d log l_x = -2 qx dk/dq.
  if (type_ == KernelType::squared_exponential) {
    d.value = signal_variance_ * std::exp(-0.5 * q);
    d.d_log_length_x = d.value * qx;
    d.d_log_length_y = d.value * qy;
  } else {
    const double r = std::sqrt(q);
    const double e = std::exp(-kSqrt5 * r);
    d.value = signal_variance_ * (1.0 + kSqrt5 * r + 5.0 * q / 3.0) * e;
    // dk/dq = -(5/6) s2 (1 + sqrt(5) r) e: finite at r = 0, unlike dk/dr / (2 r) written naively.
    const double g = (5.0 / 3.0) * signal_variance_ * (1.0 + kSqrt5 * r) * e;
    d.d_log_length_x = g * qx;
    d.d_log_length_y = g * qy;
  }
  return d;
}

Eigen::MatrixXd GpKernel::matrix(const Eigen::Ref<const PointsM>& a_m,
                                 const Eigen::Ref<const PointsM>& b_m) const {
  const Eigen::ArrayXd ax = a_m.col(0).array() / length_scale_x_m_;
  const Eigen::ArrayXd ay = a_m.col(1).array() / length_scale_y_m_;
  const Eigen::ArrayXd bx = b_m.col(0).array() / length_scale_x_m_;
  const Eigen::ArrayXd by = b_m.col(1).array() / length_scale_y_m_;
  const Eigen::Index m = a_m.rows();
  const Eigen::Index n = b_m.rows();
  Eigen::ArrayXXd q(m, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    q.col(j) = (ax - bx(j)).square() + (ay - by(j)).square();
  }
  if (type_ == KernelType::squared_exponential) {
    return (signal_variance_ * (-0.5 * q).exp()).matrix();
  }
  const Eigen::ArrayXXd r5 = (5.0 * q).sqrt();
  return (signal_variance_ * (1.0 + r5 + r5.square() / 3.0) * (-r5).exp()).matrix();
}

Eigen::VectorXd GpKernel::column(const Eigen::Ref<const PointsM>& points_m,
                                 const Eigen::Vector2d& b_m) const {
  const Eigen::ArrayXd q = ((points_m.col(0).array() - b_m.x()) / length_scale_x_m_).square() +
                           ((points_m.col(1).array() - b_m.y()) / length_scale_y_m_).square();
  if (type_ == KernelType::squared_exponential) {
    return (signal_variance_ * (-0.5 * q).exp()).matrix();
  }
  const Eigen::ArrayXd r5 = (5.0 * q).sqrt();
  return (signal_variance_ * (1.0 + r5 + r5.square() / 3.0) * (-r5).exp()).matrix();
}

}  // namespace palp::adaptive

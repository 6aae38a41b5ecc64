#pragma once
// Stationary covariance functions for Gaussian-process regression over the stage's XY plane
// (Rasmussen & Williams, "Gaussian Processes for Machine Learning", 2006, Sec. 4.2).
//
// Points are positions in metres (the GP works in SI; callers convert grid mm at the edge).
// Both kernels are functions of the scaled squared distance
//   q = (dx / l_x)^2 + (dy / l_y)^2
// with one length scale per axis (equal length scales give the isotropic kernel):
//   squared exponential  k = s2 exp(-q / 2)                                  (R&W Eq. 4.9)
//   Matern 5/2           k = s2 (1 + sqrt(5 q) + 5 q / 3) exp(-sqrt(5 q))    (R&W Eq. 4.17)
// s2 is the signal variance, in the squared units of the observations.

#include <string_view>

#include <Eigen/Core>

namespace palp::adaptive {

enum class KernelType { squared_exponential, matern52 };

// "squared_exponential" / "matern52".
[[nodiscard]] std::string_view to_string(KernelType type);
// Throws std::invalid_argument naming the value for anything but the two names above.
[[nodiscard]] KernelType kernel_type_from_string(std::string_view name);

// Points as rows: column 0 is x in metres, column 1 is y in metres.
using PointsM = Eigen::Matrix<double, Eigen::Dynamic, 2>;

class GpKernel {
 public:
  // Throws std::invalid_argument unless both length scales and the signal variance are finite
  // and > 0.
  GpKernel(KernelType type, double length_scale_x_m, double length_scale_y_m, double signal_variance);

  [[nodiscard]] KernelType type() const { return type_; }
  [[nodiscard]] double length_scale_x_m() const { return length_scale_x_m_; }
  [[nodiscard]] double length_scale_y_m() const { return length_scale_y_m_; }
  [[nodiscard]] double signal_variance() const { return signal_variance_; }

  [[nodiscard]] double operator()(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m) const;

  // Covariance matrix between the rows of a_m and the rows of b_m (a.rows() x b.rows()),
  // computed with array expressions (vectorised exp) rather than a scalar double loop.
  [[nodiscard]] Eigen::MatrixXd matrix(const Eigen::Ref<const PointsM>& a_m,
                                       const Eigen::Ref<const PointsM>& b_m) const;
  // Covariance between every row of points_m and one point: a column vector.
  [[nodiscard]] Eigen::VectorXd column(const Eigen::Ref<const PointsM>& points_m,
                                       const Eigen::Vector2d& b_m) const;

  // k and its derivatives with respect to log l_x and log l_y for one offset (dx, dy) in
  // metres. The derivative with respect to log s2 is k itself.
  struct Derivatives {
    double value = 0.0;
    double d_log_length_x = 0.0;
    double d_log_length_y = 0.0;
  };
  [[nodiscard]] Derivatives derivatives(double dx_m, double dy_m) const;

 private:
  KernelType type_;
  double length_scale_x_m_;
  double length_scale_y_m_;
  double signal_variance_;
};

}  // namespace palp::adaptive

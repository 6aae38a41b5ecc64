#pragma once
// Householder QR of a tall N x 2 matrix A, kept as its two reflectors. It gives, with
// fixed sizes and no allocation, everything the model needs from A:
//   (A^T)^+ b                 the minimum-norm solution of A^T x = b (Eqs. (14), (15), (17)),
//   (I - (A^T)^+ A^T) x       the projection onto Nul(A^T) (Eqs. (14), (17)),
//   an orthonormal basis of Nul(A^T) (Eq. (30)).
// It handles rank 1 (the straight configuration, where the second column vanishes)
// without 0/0: the closed form (A^T)^+ = A (A^T A)^-1 of the paper needs rank 2.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace palp::core::detail {

template <int N>
class ColumnSpace {
 public:
  using VectorN = Eigen::Matrix<double, N, 1>;
  using MatrixN2 = Eigen::Matrix<double, N, 2>;

  // Columns whose remaining part is below rank_tolerance times the larger column norm
  // count as dependent.
  explicit ColumnSpace(const MatrixN2& A, double rank_tolerance = 1e-12) {
    double alpha1 = 0.0;
    v1_ = reflector(A.col(0), 0, alpha1);
    VectorN c1 = A.col(1);
    c1 -= 2.0 * v1_ * v1_.dot(c1);
    r00_ = alpha1;
    r01_ = c1(0);
    c1(0) = 0.0;
    double alpha2 = 0.0;
    v2_ = reflector(c1, 1, alpha2);
    r11_ = alpha2;
    const double scale = std::max(std::abs(r00_), std::hypot(r01_, r11_));
    if (scale == 0.0) {
      rank_ = 0;
    } else if (std::abs(r00_) <= rank_tolerance * scale) {
      rank_ = 0;  // first column vanishes: not expected for the robot's Jacobians
    } else if (std::abs(r11_) <= rank_tolerance * scale) {
      rank_ = 1;
    } else {
      rank_ = 2;
    }
  }

  int rank() const { return rank_; }
  double r00() const { return r00_; }
  double r01() const { return r01_; }
  double r11() const { return r11_; }

  VectorN apply_q(VectorN x) const {  // Q x = H1 H2 x
    x -= 2.0 * v2_ * v2_.dot(x);
    x -= 2.0 * v1_ * v1_.dot(x);
    return x;
  }
  VectorN apply_qt(VectorN x) const {  // Q^T x = H2 H1 x
    x -= 2.0 * v1_ * v1_.dot(x);
    x -= 2.0 * v2_ * v2_.dot(x);
    return x;
  }

  // (A^T)^+ b: A^T x = R^T (Q^T x)_{0..1}; solve the triangular system for y = Q^T x.
  VectorN transpose_pinv_times(const Eigen::Vector2d& b) const {
    VectorN y = VectorN::Zero();
    if (rank_ == 2) {
      y(0) = b(0) / r00_;
      y(1) = (b(1) - r01_ * y(0)) / r11_;
    } else if (rank_ == 1) {  // A = q0 [r00 r01]: least squares for q0 . x
      y(0) = (r00_ * b(0) + r01_ * b(1)) / (r00_ * r00_ + r01_ * r01_);
    }
    return apply_q(y);
  }

  // (I - (A^T)^+ A^T) x: drop the components along the range of A.
  VectorN project_onto_transpose_null(const VectorN& x) const {
    VectorN y = apply_qt(x);
    y.head(rank_).setZero();
    return apply_q(y);
  }

  // Q e_k: columns rank..N-1 are an orthonormal basis of Nul(A^T).
  VectorN q_column(int k) const { return apply_q(VectorN::Unit(k)); }

  template <int K>
  Eigen::Matrix<double, N, K> null_basis() const {
    Eigen::Matrix<double, N, K> B;
    for (int j = 0; j < K; ++j) B.col(j) = q_column(N - K + j);
    return B;
  }

 private:
  // Unit v with (I - 2 v v^T) x = alpha e_slot. For the second reflector x(0) is zero,
  // so v(0) = 0 and the reflector leaves slot 0 alone. A zero x gives v = 0 (identity).
  static VectorN reflector(const VectorN& x, int slot, double& alpha) {
    const double norm = x.norm();
    if (norm == 0.0) {
      alpha = 0.0;
      return VectorN::Zero();
    }
    alpha = x(slot) >= 0.0 ? -norm : norm;
    VectorN v = x;
    v(slot) -= alpha;
    v /= v.norm();
    return v;
  }

  VectorN v1_ = VectorN::Zero();
  VectorN v2_ = VectorN::Zero();
  double r00_ = 0.0, r01_ = 0.0, r11_ = 0.0;
  int rank_ = 0;
};

}  // namespace palp::core::detail

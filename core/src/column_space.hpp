#pragma once
// Householder QR of a tall N x 2 matrix A (Eigen's reflectors, on fixed sizes: no
// allocation). It gives everything the model needs from A:
//   (A^T)^+ b                 the minimum-norm solution of A^T x = b (Eqs. (14), (15), (17)),
//   (I - (A^T)^+ A^T) x       the projection onto Nul(A^T) (Eqs. (14), (17)),
//   an orthonormal basis of Nul(A^T) (Eq. (30)).
// It handles rank 1 (the straight configuration, where the second column vanishes)
// without 0/0: the closed form (A^T)^+ = A (A^T A)^-1 of the paper needs rank 2.
// Without column pivoting R keeps the columns' order, which Eq. (23) reads the right
// singular vectors in.

#include <Eigen/Core>
#include <Eigen/Householder>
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
    // The two reflectors of Eigen's HouseholderQR, made with the same makeHouseholder
    // on fixed-size segments: HouseholderQR<MatrixN2> itself walks run-time sized
    // blocks and makes the sensing hot path slower than this whole factorisation.
    Eigen::Matrix<double, N - 1, 1> essential0;
    A.col(0).makeHouseholder(essential0, tau_[0], r00_);
    v_[0] << 1.0, essential0;
    VectorN a1 = A.col(1);
    reflect(0, a1);
    r01_ = a1(0);
    Eigen::Matrix<double, N - 2, 1> essential1;
    a1.template tail<N - 1>().makeHouseholder(essential1, tau_[1], r11_);
    v_[1] << 0.0, 1.0, essential1;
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

  // (A^T)^+ b: A^T x = R^T (Q^T x)_{0..1}; solve the triangular system for y = Q^T x.
  VectorN transpose_pinv_times(const Eigen::Vector2d& b) const {
    VectorN y = VectorN::Zero();
    if (rank_ == 2) {
      y(0) = b(0) / r00();
      y(1) = (b(1) - r01() * y(0)) / r11();
    } else if (rank_ == 1) {  // A = q0 [r00 r01]: least squares for q0 . x
      y(0) = (r00() * b(0) + r01() * b(1)) / (r00() * r00() + r01() * r01());
    }
    return apply_q(y);
  }

  // (I - (A^T)^+ A^T) x: drop the components along the range of A.
  VectorN project_onto_transpose_null(const VectorN& x) const {
    VectorN y = apply_qt(x);
    y.head(rank_).setZero();
    return apply_q(y);
  }

  // Columns N-K..N-1 of Q; with K <= N - rank they are an orthonormal basis of Nul(A^T).
  template <int K>
  Eigen::Matrix<double, N, K> null_basis() const {
    Eigen::Matrix<double, N, K> B;
    for (int j = 0; j < K; ++j) B.col(j) = apply_q(VectorN::Unit(N - K + j));
    return B;
  }

 private:
  // Q = H_0 H_1 with H_k = I - tau_k v_k v_k^T, v_k = [0..0 1 essential_k] as Eigen
  // stores them below the diagonal. Applied here on fixed-size segments: Eigen's
  // householderQ() walks run-time sized blocks, which costs more than the 6x2
  // factorisation itself.
  void reflect(int k, VectorN& x) const { x -= (tau_[k] * v_[k].dot(x)) * v_[k]; }
  VectorN apply_q(VectorN x) const {  // Q x = H_0 H_1 x
    reflect(1, x);
    reflect(0, x);
    return x;
  }
  VectorN apply_qt(VectorN x) const {  // Q^T x = H_1 H_0 x
    reflect(0, x);
    reflect(1, x);
    return x;
  }

  VectorN v_[2];
  double tau_[2];
  double r00_, r01_, r11_;
  int rank_ = 0;
};

}  // namespace palp::core::detail

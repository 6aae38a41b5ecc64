#pragma once
// The one helper every suite uses to compare matrices: on failure it prints both
// matrices in full, and the largest difference.

#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>

namespace palp::testing {

template <typename A, typename B>
::testing::AssertionResult MatricesNear(const char* a_expr, const char* b_expr, const char* /*tol_expr*/,
                                        const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b,
                                        double tolerance) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << a_expr << " is " << a.rows() << "x" << a.cols() << " but "
                                         << b_expr << " is " << b.rows() << "x" << b.cols();
  }
  const double max_diff = (a.template cast<double>() - b.template cast<double>()).cwiseAbs().maxCoeff();
  if (max_diff <= tolerance && a.allFinite() && b.allFinite()) {
    return ::testing::AssertionSuccess();
  }
  const Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "\n", "  [", "]");
  std::ostringstream msg;
  msg << "max |" << a_expr << " - " << b_expr << "| = " << max_diff << " > " << tolerance << "\n"
      << a_expr << " =\n"
      << a.format(fmt) << "\n"
      << b_expr << " =\n"
      << b.format(fmt);
  return ::testing::AssertionFailure() << msg.str();
}

}  // namespace palp::testing

#define EXPECT_MATRIX_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::palp::testing::MatricesNear, a, b, tol)
#define ASSERT_MATRIX_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::palp::testing::MatricesNear, a, b, tol)

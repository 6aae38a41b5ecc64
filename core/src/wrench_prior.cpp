#include "palp/core/wrench_prior.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "palp/core/screw_metric.hpp"

namespace palp::core {
namespace {

constexpr double kUnitTolerance = 1e-6;

void require_unit(const char* name, const Vector3& n) {
  if (!n.allFinite() || std::abs(n.norm() - 1.0) > kUnitTolerance) {
    std::ostringstream msg;
    msg << name << " must be a unit vector, got [" << n.transpose() << "] (norm " << n.norm() << ")";
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

WrenchPrior::WrenchPrior(Kind kind, const Matrix6& S_e, const Vector6& W_se, std::string name)
    : kind_(kind), S_e_(S_e), W_se_(W_se), name_(std::move(name)) {
  // S_screw = D^-1 S D^-1 with D = diag(1,1,1,1000,1000,1000), so that the cost of (19) is
  // the same number in either metric.
  Vector6 d_inv = Vector6::Ones();
  d_inv.tail<3>().setConstant(kScrewLengthUnit_m);
  S_e_screw_ = d_inv.asDiagonal() * S_e_ * d_inv.asDiagonal();
  W_se_screw_ = wrench_to_screw_units(W_se_);
}

WrenchPrior WrenchPrior::none() { return WrenchPrior(Kind::kNone, Matrix6::Zero(), Vector6::Zero(), "none"); }

WrenchPrior WrenchPrior::weighted(const Matrix6& S_e, const Vector6& W_se, std::string name) {
  if (!S_e.allFinite() || !W_se.allFinite()) {
    throw std::invalid_argument("weighted prior: S_e and W_se must be finite");
  }
  const double scale = std::max(1.0, S_e.cwiseAbs().maxCoeff());
  if ((S_e - S_e.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    throw std::invalid_argument("weighted prior: S_e must be symmetric");
  }
  const Eigen::SelfAdjointEigenSolver<Matrix6> eig(S_e);
  if (eig.eigenvalues().minCoeff() < -1e-12 * scale) {
    std::ostringstream msg;
    msg << "weighted prior: S_e must be positive semi-definite, smallest eigenvalue "
        << eig.eigenvalues().minCoeff();
    throw std::invalid_argument(msg.str());
  }
  return WrenchPrior(Kind::kWeighted, S_e, W_se, std::move(name));
}

WrenchPrior WrenchPrior::point_contact_with_friction(const Vector3& n_n_B, const Vector3& n_t_B) {
  require_unit("n_n_B", n_n_B);
  require_unit("n_t_B", n_t_B);
  if (std::abs(n_n_B.dot(n_t_B)) > kUnitTolerance) {
    std::ostringstream msg;
    msg << "n_n_B and n_t_B must be orthogonal, got n_n . n_t = " << n_n_B.dot(n_t_B);
    throw std::invalid_argument(msg.str());
  }
  // Eq. (21): penalise the force along n_t x n_n and every moment component.
  const Vector3 m = n_t_B.cross(n_n_B).normalized();
  Matrix6 S_e = Matrix6::Zero();
  S_e.topLeftCorner<3, 3>() = m * m.transpose();
  S_e.bottomRightCorner<3, 3>().setIdentity();
  Vector6 W_se = Vector6::Zero();
  W_se.head<3>() = n_t_B + n_n_B;  // c_t = c_n = 1: any values, S_e ignores them
  WrenchPrior prior(Kind::kWeighted, S_e, W_se, "point-contact-with-friction");
  prior.normal_B_ = n_n_B;
  return prior;
}

WrenchPrior WrenchPrior::xy_plane() {
  Vector6 diag;
  diag << 0, 0, 1, 1, 1, 1;
  Vector6 W_se;
  W_se << 1, 1, 0, 0, 0, 0;
  return WrenchPrior(Kind::kWeighted, Matrix6(diag.asDiagonal()), W_se, "xy-plane");
}

WrenchPrior WrenchPrior::frictionless_normal(const Vector3& n_B) {
  require_unit("n_B", n_B);
  // For reference only (the sensor fits the single unknown directly): the equivalent
  // weights penalise force off the normal and every moment.
  Matrix6 S_e = Matrix6::Zero();
  S_e.topLeftCorner<3, 3>() = Matrix3::Identity() - n_B * n_B.transpose();
  S_e.bottomRightCorner<3, 3>().setIdentity();
  WrenchPrior prior(Kind::kForceAlongNormal, S_e, Vector6::Zero(), "frictionless-normal");
  prior.normal_B_ = n_B;
  return prior;
}

}  // namespace palp::core

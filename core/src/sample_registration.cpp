#include "palp/core/sample_registration.hpp"

#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "palp/core/notation.hpp"

namespace palp::core {
namespace {

Eigen::Matrix2d rotation(double theta_rad) { return Eigen::Rotation2Dd(theta_rad).toRotationMatrix(); }

std::string mm_pair(const Eigen::Vector2d& p_m) {
  std::ostringstream out;
  out << "(" << m_to_mm(p_m.x()) << ", " << m_to_mm(p_m.y()) << ") mm";
  return out.str();
}

}  // namespace

Eigen::Vector2d SampleRegistration::stage_xy_m(const Eigen::Vector2d& p_K_m) const {
  return rotation(theta_rad) * p_K_m + p_origin_S_m;
}

Eigen::Vector2d SampleRegistration::sample_xy_m(const Eigen::Vector2d& stage_m) const {
  return rotation(theta_rad).transpose() * (stage_m - p_origin_S_m);
}

void check_registration_marks(const std::vector<Eigen::Vector2d>& p_K_m) {
  const std::size_t n = p_K_m.size();
  if (n < 2)
    throw std::invalid_argument("registration: at least 2 marks are needed, got " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (!p_K_m[i].allFinite()) {
      throw std::invalid_argument("registration: mark " + std::to_string(i + 1) + " is not finite");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if ((p_K_m[i] - p_K_m[j]).norm() < kMinMarkSeparationM) {
        throw std::invalid_argument("registration: marks " + std::to_string(j + 1) + " and " +
                                    std::to_string(i + 1) + " coincide (sample " + mm_pair(p_K_m[j]) +
                                    " and " + mm_pair(p_K_m[i]) +
                                    "): marks must be at least 1 mm apart to give the rotation");
      }
    }
  }
}

RegistrationFit fit_sample_registration(const std::vector<Eigen::Vector2d>& p_K_m,
                                        const std::vector<Eigen::Vector2d>& p_S_m) {
  if (p_K_m.size() != p_S_m.size()) {
    throw std::invalid_argument("registration: " + std::to_string(p_K_m.size()) + " sample marks but " +
                                std::to_string(p_S_m.size()) + " stage positions");
  }
  check_registration_marks(p_K_m);
  const std::size_t n = p_K_m.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!p_S_m[i].allFinite()) {
      throw std::invalid_argument("registration: the stage position of mark " + std::to_string(i + 1) +
                                  " is not finite");
    }
  }
  Eigen::Vector2d c_K = Eigen::Vector2d::Zero();
  Eigen::Vector2d c_S = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    c_K += p_K_m[i];
    c_S += p_S_m[i];
  }
  c_K /= static_cast<double>(n);
  c_S /= static_cast<double>(n);
  // 2D Kabsch: the rotation maximising sum b_i . R a_i is the angle of sum (a . b, a x b).
  double dot = 0.0;
  double cross = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = p_K_m[i] - c_K;
    const Eigen::Vector2d b = p_S_m[i] - c_S;
    dot += a.dot(b);
    cross += a.x() * b.y() - a.y() * b.x();
  }
  RegistrationFit fit;
  fit.registration.theta_rad = std::atan2(cross, dot);
  fit.registration.p_origin_S_m = c_S - rotation(fit.registration.theta_rad) * c_K;
  fit.marks = static_cast<int>(n);
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = (fit.registration.stage_xy_m(p_K_m[i]) - p_S_m[i]).norm();
    fit.residuals_m.push_back(r);
    sum_sq += r * r;
  }
  fit.rms_m = std::sqrt(sum_sq / static_cast<double>(n));
  return fit;
}

}  // namespace palp::core

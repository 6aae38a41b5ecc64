#pragma once
// The sample's registration: where the sample lies on the stage, in the stage's XY plane.
// The stage moves the sample under a fixed tip, so what a scan needs is the stage position
// (MPos x, y of frame S) that puts the tip over a point of the sample (x, y in frame K):
//
//   s = R(theta) k + o        (R a rotation about z by theta, o the stage position over
//                              the sample's origin)
//
// It is a rigid map of the plane (the sample neither stretches nor mirrors: moving the stage
// by +x moves the tip by -x over the sample, a half turn, not a reflection). A sample lying
// parallel to the stage axes has theta = 180 deg. Heights are not part of it.
//
// Fitted from marks: sample points of known coordinates and the stage positions read when
// the tip was over each (2D Kabsch: the rotation and translation minimising the squared
// distances). Lengths in metres.

#include <vector>

#include <Eigen/Core>

namespace palp::core {

struct SampleRegistration {
  double theta_rad = 0.0;                                  // rotation of the sample's axes on the stage
  Eigen::Vector2d p_origin_S_m = Eigen::Vector2d::Zero();  // stage position over the sample's origin

  // The stage position over the sample point p_K_m, and back.
  Eigen::Vector2d stage_xy_m(const Eigen::Vector2d& p_K_m) const;
  Eigen::Vector2d sample_xy_m(const Eigen::Vector2d& stage_m) const;
};

struct RegistrationFit {
  SampleRegistration registration;
  std::vector<double> residuals_m;  // per mark: |R k + o - s|
  double rms_m = 0.0;               // RMS of the residuals (0 for marks that fit exactly)
  int marks = 0;
};

// The closest marks that still give a rotation: two marks nearer than this in sample
// coordinates are refused as coincident.
inline constexpr double kMinMarkSeparationM = 1e-3;

// Throws std::invalid_argument for fewer than two marks, a value that is not finite, or two
// marks closer than kMinMarkSeparationM (naming them, 1-based, with their coordinates in mm):
// marks that cannot give a rotation, refused before anyone sights them.
void check_registration_marks(const std::vector<Eigen::Vector2d>& p_K_m);

// Least squares over the marks (sample point p_K_m[i] seen at stage position p_S_m[i]).
// Throws std::invalid_argument for sizes that differ, a stage position that is not finite,
// and the marks check_registration_marks refuses.
RegistrationFit fit_sample_registration(const std::vector<Eigen::Vector2d>& p_K_m,
                                        const std::vector<Eigen::Vector2d>& p_S_m);

}  // namespace palp::core

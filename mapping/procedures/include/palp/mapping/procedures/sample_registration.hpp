#pragma once
// The sample's registration procedure: the robot holds the scan's probing configuration (the
// tip's place over the stage depends on it), the stage lifts to region.safe_z_mm, and for
// each mark a MarkSighter (the operator, or the simulator's) puts the tip over it; the
// stage position is then read through the stage's driver. The sample -> stage map is fitted
// from those positions (core::fit_sample_registration).

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "palp/core/sample_registration.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/operator_io/mark_sighter.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/robot.hpp"

namespace palp::procedures {

struct RegistrationMark {
  Eigen::Vector2d sample_mm = Eigen::Vector2d::Zero();  // known, on the sample (frame K)
  Eigen::Vector2d stage_mm = Eigen::Vector2d::Zero();   // read from the stage, tip over it
};

struct RegistrationResult {
  std::vector<RegistrationMark> marks;
  core::RegistrationFit fit;
  core::Configuration psi;  // the robot's configuration the marks were sighted with
};

struct RegistrationOptions {
  std::vector<Eigen::Vector2d> marks_mm;    // sample coordinates, at least 2, 1 mm apart
  core::Configuration psi;                  // the configuration the scan will probe with
  double safe_z_mm = 0.0;                   // stage Z clear of the sample
  double settle_s = 0.2;                    // wait after the tip is over a mark, before reading
  const std::atomic<bool>* stop = nullptr;  // checked between and within the steps
};

// Fits marks whose stage positions are known (no device). Throws std::invalid_argument for
// marks core::fit_sample_registration refuses.
RegistrationResult fit_registration_marks(std::vector<RegistrationMark> marks,
                                          const core::Configuration& psi);

// How far a mark's fitted stage position may lie outside the stage's travel: about a sighting
// error. Beyond it, the stage positions do not fit the marks' layout.
inline constexpr double kRegistrationTravelSlackMm = 1.0;

// Why the fit must not be stored, or nothing: a rotation, origin or residual that is not
// finite (positions that overflow the fit), or a mark whose fitted stage position lies more
// than kRegistrationTravelSlackMm outside the stage's X/Y travel [travel_min_mm, travel_max_mm]
// (stage positions inconsistent with the marks' spacing).
std::optional<std::string> registration_fit_problem(const RegistrationResult& result,
                                                    const Eigen::Vector2d& travel_min_mm,
                                                    const Eigen::Vector2d& travel_max_mm);

// Runs the procedure. A stop request, or a sighter that reports kInterrupted, ends it with
// DeviceErrorKind::kInterrupted; device failures come back as the error. Throws
// std::invalid_argument for unusable marks before any device moves.
devices::Expected<RegistrationResult> run_sample_registration(devices::Positioner& stage,
                                                              devices::Robot& robot, devices::Clock& clock,
                                                              devices::operator_io::MarkSighter& sighter,
                                                              const RegistrationOptions& options);

}  // namespace palp::procedures

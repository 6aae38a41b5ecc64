#include "palp/mapping/scan/plan/continuous_plan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/SVD>

#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"
#include "palp/mapping/scan/plan/planner.hpp"

namespace palp::scan {

std::vector<PlannedLine> planned_lines(const RegionConfig& region, const CalibrationConfig& calibration,
                                       field::RowAxis axis) {
  const int nx = region.nx();
  const int ny = region.ny();
  const double x_end = region.origin_mm[0] + (nx - 1) * region.step_mm;
  const double y_end = region.origin_mm[1] + (ny - 1) * region.step_mm;
  std::vector<PlannedLine> lines;
  const int count = axis == field::RowAxis::kY ? nx : ny;
  lines.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const bool back = i % 2 == 1;
    PlannedLine l;
    l.index = i;
    if (axis == field::RowAxis::kY) {
      const double x = region.origin_mm[0] + i * region.step_mm;
      l.from = {x, back ? y_end : region.origin_mm[1]};
      l.to = {x, back ? region.origin_mm[1] : y_end};
    } else {
      const double y = region.origin_mm[1] + i * region.step_mm;
      l.from = {back ? x_end : region.origin_mm[0], y};
      l.to = {back ? region.origin_mm[0] : x_end, y};
    }
    l.from_S_mm = stage_xy_mm(calibration, l.from[0], l.from[1]);
    l.to_S_mm = stage_xy_mm(calibration, l.to[0], l.to[1]);
    lines.push_back(l);
  }
  return lines;
}

core::Vector3 region_axis_S(const CalibrationConfig& calibration, double dx, double dy) {
  const Array2 o = stage_xy_mm(calibration, 0.0, 0.0);
  const Array2 e = stage_xy_mm(calibration, dx, dy);
  return core::Vector3(e[0] - o[0], e[1] - o[1], 0.0).normalized();
}

void ContinuousOptions::validate() const {
  if (!(speed_mm_per_s > 0.0 && speed_mm_per_s <= 100.0))
    throw std::invalid_argument(
        fmt::format("continuous.speed_mm_per_s = {}: must be in (0, 100]", speed_mm_per_s));
  if (!(bin_mm > 0.0 && bin_mm <= 50.0))
    throw std::invalid_argument(fmt::format("continuous.bin_mm = {}: must be in (0, 50]", bin_mm));
  registration.validate();
  segments.validate();
}

double sliding_noise_gain(const core::RobotParameters& params, const core::Configuration& psi,
                          const core::Vector3& n_n_B, const core::Vector3& n_t_B) {
  // The load cells see tau up to a common offset (pretension; Nul(J_q^T) = span{[1 1 1]}), so
  // the columns of d tau / d (F_n, F_t) count without their common mode.
  const core::Vector3 tau0 = core::actuation_forces(params, psi, core::Vector6::Zero());
  const auto column = [&](const core::Vector3& f_B) {
    core::Vector6 W = core::Vector6::Zero();
    W.head<3>() = f_B;
    core::Vector3 d = core::actuation_forces(params, psi, W) - tau0;
    return core::Vector3(d.array() - d.mean());
  };
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = column(n_n_B.normalized());
  A.col(1) = column(n_t_B.normalized());
  const double sigma_min = Eigen::JacobiSVD<Eigen::Matrix<double, 3, 2>>(A).singularValues()(1);
  return sigma_min > 0.0 ? 1.0 / sigma_min : std::numeric_limits<double>::infinity();
}

field::RowAxis best_row_axis(const core::RobotParameters& params, const core::Configuration& psi,
                             const core::Matrix3& R_BS, const core::Vector3& normal_S,
                             const core::Vector3& x_axis_S, const core::Vector3& y_axis_S) {
  const auto gain = [&](const core::Vector3& axis_S) {
    const core::Vector3 t_S = (axis_S - axis_S.dot(normal_S) * normal_S).normalized();
    return sliding_noise_gain(params, psi, R_BS * normal_S, R_BS * t_S);
  };
  return gain(y_axis_S) < gain(x_axis_S) ? field::RowAxis::kY : field::RowAxis::kX;
}

ContinuousOptions continuous_options(const ScanConfig& config) {
  ContinuousOptions o;
  o.speed_mm_per_s = config.continuous.speed_mm_per_s;
  o.bin_mm = config.continuous.bin_mm;
  o.registration.registration_step_mm = config.continuous.registration_step_mm;
  o.registration.mode =
      config.continuous.adaptive_registration ? RegistrationMode::kAdaptive : RegistrationMode::kLattice;
  o.registration.plane_tolerance_mm = config.continuous.max_depth_error_mm;
  o.registration.contact_sigma_mm = config.continuous.registration_contact_sigma_mm;
  o.segments.max_depth_error_mm = config.continuous.max_depth_error_mm;
  o.tare_interval_s = config.continuous.tare_interval_s;
  o.tare_readings = config.continuous.tare_readings;
  return o;
}

ContinuousEstimate estimate_continuous(const ScanConfig& config, const core::Configuration& psi) {
  const ContinuousOptions options = continuous_options(config);
  const StageLimits& stage = config.stage;
  const ProbeConfig& probe = config.probe;
  const CalibrationConfig& calibration = config.calibration;
  ContinuousEstimate e;
  const double reading_s = 1.0 / config.loadcells.rate_hz;
  const double z_rate = stage.max_rate_mm_per_min[2];
  const double z_accel = stage.acceleration_mm_per_s2[2];
  const double approach = std::min(probe.approach_feed_mm_per_min, z_rate);
  const double rapid = std::numeric_limits<double>::infinity();  // capped by each axis' max rate

  const std::vector<LatticeContact> lattice =
      coarse_lattice(config.region, calibration, options.registration);
  e.lattice_points = static_cast<int>(lattice.size());
  const double search_s = contact_search_s(config);
  const double lift_s = trapezoidal_move_s(probe.clearance_mm, z_rate, z_accel);
  for (std::size_t i = 0; i < lattice.size(); ++i) {
    if (i > 0) {
      e.registration_s += stage_move_s({lattice[i - 1].stage_x_mm, lattice[i - 1].stage_y_mm, 0.0},
                                       {lattice[i].stage_x_mm, lattice[i].stage_y_mm, 0.0}, stage, rapid);
    }
    // The curve method fits each contact: the lattice is too coarse for a neighbour's contact
    // to place the stroke, so each point is searched and then stroked around its crossing.
    e.registration_s += search_s;
    if (probe.method == ProbeMethod::kCurve) e.registration_s += curve_stroke_s(config, true);
    e.registration_s += lift_s;
  }
  e.tare_s = config.tare.readings * reading_s;

  const core::Matrix3 R_BS = config.geometry.R_BS();
  const core::Vector3 normal_S = R_BS.transpose() * config.geometry.contact_normal_B;
  e.axis = best_row_axis(config.robot.parameters, psi, R_BS, normal_S, region_axis_S(calibration, 1.0, 0.0),
                         region_axis_S(calibration, 0.0, 1.0));
  const std::vector<PlannedLine> lines = planned_lines(config.region, calibration, e.axis);
  e.lines = static_cast<int>(lines.size());
  const double slide_feed = std::min(core::per_s_to_per_min(options.speed_mm_per_s),
                                     std::min(stage.max_rate_mm_per_min[0], stage.max_rate_mm_per_min[1]));
  double since_tare_s = 0.0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const PlannedLine& l = lines[i];
    e.sliding_s += stage_move_s({l.from_S_mm[0], l.from_S_mm[1], 0.0}, {l.to_S_mm[0], l.to_S_mm[1], 0.0},
                                stage, slide_feed);
    // The move in contact onto the next line, or after a line that ends tare_interval_s after the
    // last baseline: up just clear, the baseline, over, and down at the approach feed.
    since_tare_s += stage_move_s({l.from_S_mm[0], l.from_S_mm[1], 0.0}, {l.to_S_mm[0], l.to_S_mm[1], 0.0},
                                 stage, slide_feed);
    const bool hop = since_tare_s >= options.tare_interval_s;
    const double hover_mm = kHoverGapMm + probe.depth_mm;
    if (hop) {
      e.line_changes_s += trapezoidal_move_s(hover_mm, z_rate, z_accel) + options.tare_readings * reading_s;
      since_tare_s = 0.0;
    }
    if (i + 1 < lines.size()) {
      const PlannedLine& n = lines[i + 1];
      const Array3 end{l.to_S_mm[0], l.to_S_mm[1], 0.0};
      const Array3 next{n.from_S_mm[0], n.from_S_mm[1], 0.0};
      const double change_s =
          hop ? stage_move_s(end, next, stage, rapid) + trapezoidal_move_s(hover_mm, approach, z_accel)
              : stage_move_s(end, next, stage, slide_feed);
      e.line_changes_s += change_s;
      since_tare_s += change_s;
    }
  }
  // Down onto the first line and up from the last.
  e.line_changes_s += trapezoidal_move_s(probe.clearance_mm + probe.depth_mm, approach, z_accel) + lift_s;
  e.total_s = e.registration_s + e.tare_s + e.sliding_s + e.line_changes_s;
  return e;
}

}  // namespace palp::scan

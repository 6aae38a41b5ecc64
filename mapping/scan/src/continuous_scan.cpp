#include "palp/mapping/scan/continuous_scan.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/SVD>

#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"

namespace palp::mapping {
namespace {

using devices::Expected;
using devices::Status;

double seconds(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }

core::Vector3 mm_point(const RowWaypoint& w) { return core::mm_to_m(core::Vector3(w.x_mm, w.y_mm, w.z_mm)); }

// One line of the grid along the row axis, in the serpentine direction.
struct Line {
  int index = 0;
  double x0_mm = 0.0, y0_mm = 0.0, x1_mm = 0.0, y1_mm = 0.0;
};

std::vector<Line> grid_lines(const RegionConfig& region, RowAxis axis) {
  const int nx = region.nx();
  const int ny = region.ny();
  const double x_end = region.origin_mm[0] + (nx - 1) * region.step_mm;
  const double y_end = region.origin_mm[1] + (ny - 1) * region.step_mm;
  std::vector<Line> lines;
  const int count = axis == RowAxis::kY ? nx : ny;
  lines.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const bool back = i % 2 == 1;
    Line l;
    l.index = i;
    if (axis == RowAxis::kY) {
      const double x = region.origin_mm[0] + i * region.step_mm;
      l = {i, x, back ? y_end : region.origin_mm[1], x, back ? region.origin_mm[1] : y_end};
    } else {
      const double y = region.origin_mm[1] + i * region.step_mm;
      l = {i, back ? x_end : region.origin_mm[0], y, back ? region.origin_mm[0] : x_end, y};
    }
    lines.push_back(l);
  }
  return lines;
}

}  // namespace

void ContinuousOptions::validate() const {
  if (!(speed_mm_per_s > 0.0 && speed_mm_per_s <= 100.0))
    throw std::invalid_argument(
        fmt::format("continuous.speed_mm_per_s = {}: must be in (0, 100]", speed_mm_per_s));
  if (!(bin_mm > 0.0 && bin_mm <= 50.0))
    throw std::invalid_argument(fmt::format("continuous.bin_mm = {}: must be in (0, 50]", bin_mm));
  registration.validate();
  segments.validate();
}

std::size_t ContinuousResult::readings() const {
  std::size_t n = 0;
  for (const auto& l : lines) n += l.readings.size();
  return n;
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

RowAxis best_row_axis(const core::RobotParameters& params, const core::Configuration& psi,
                      const core::Matrix3& R_BS, const core::Vector3& normal_S) {
  const auto gain = [&](const core::Vector3& axis_S) {
    const core::Vector3 t_S = (axis_S - axis_S.dot(normal_S) * normal_S).normalized();
    return sliding_noise_gain(params, psi, R_BS * normal_S, R_BS * t_S);
  };
  return gain(core::Vector3::UnitY()) < gain(core::Vector3::UnitX()) ? RowAxis::kY : RowAxis::kX;
}

Expected<ContinuousResult> run_continuous(const ScanConfig& config, Rig rig, const core::Configuration& psi,
                                          const ContinuousOptions& options, const std::atomic<bool>* stop) {
  options.validate();
  if (config.calibration.sample_frame)
    throw std::invalid_argument(
        "continuous scan: a region in sample coordinates (calibration.registration) is "
        "not supported yet");
  const auto started = rig.clock.now();
  const auto stopped = [&] { return stop != nullptr && stop->load(); };
  auto surface = register_surface(config, rig, psi, options.registration, stop);
  if (!surface) return surface.error();
  ContinuousResult out{std::move(*surface)};
  out.registration_s = out.surface.elapsed_s;
  const FittedSurface& fit = out.surface.surface;

  const core::Matrix3 R_BS = config.geometry.R_BS();
  const double cx = config.region.origin_mm[0] + 0.5 * config.region.size_mm[0];
  const double cy = config.region.origin_mm[1] + 0.5 * config.region.size_mm[1];
  out.axis = best_row_axis(config.robot.parameters, psi, R_BS, fit.normal_S(cx, cy));

  const double depth = config.probe.depth_mm;
  const double clearance = config.probe.clearance_mm;
  const core::Vector3 rates = rig.stage.max_rate_mm_per_min();
  const double travel_feed = std::min(rates(0), rates(1));
  const double slide_feed = std::min(core::per_s_to_per_min(options.speed_mm_per_s), travel_feed);

  // Lifts the tip clear of the surface where the stage stands.
  const auto lift = [&]() -> Status {
    auto p = rig.stage.position_m();
    if (!p) return p.error();
    const core::Vector3 p_mm = core::m_to_mm(*p);
    const double z_clear = fit.height_mm(p_mm.x(), p_mm.y()) - clearance;
    return rig.stage.move_to(core::mm_to_m(core::Vector3(p_mm.x(), p_mm.y(), std::min(p_mm.z(), z_clear))),
                             travel_feed);
  };
  // Lifts, then moves clear above (x, y).
  const auto clear_above = [&](double x_mm, double y_mm) -> Status {
    if (auto s = lift(); !s) return s;
    const double z_clear = fit.height_mm(x_mm, y_mm) - clearance;
    return rig.stage.move_to(core::mm_to_m(core::Vector3(x_mm, y_mm, z_clear)), travel_feed);
  };
  // Puts the tip down at a line's first waypoint from clear above it.
  const auto put_down = [&](const RowWaypoint& w) -> Status {
    if (auto s = clear_above(w.x_mm, w.y_mm); !s) return s;
    return rig.stage.move_to(mm_point(w), config.probe.approach_feed_mm_per_min);
  };
  const auto fail = [&](const devices::DeviceError& e) -> Expected<ContinuousResult> {
    (void)lift();  // the failure is the error to report
    return e;
  };

  const std::vector<Line> lines = grid_lines(config.region, out.axis);
  // The baseline out of contact at psi, above the first line's start, as a probe's tare.
  std::optional<core::Vector3> tare;
  {
    if (auto s = clear_above(lines.front().x0_mm, lines.front().y0_mm); !s) return fail(s.error());
    auto tau = rig.robot.read_tau(config.tare.readings);
    if (!tau) return fail(tau.error());
    tare = tau->tau_N;
  }
  SlidingOptions sliding = options.sliding;
  sliding.safety_force_limit_N = core::grams_to_newtons(config.probe.safety_force_limit_g);
  SlidingSegment segment(rig, config.robot.parameters, psi, R_BS, tare, sliding);
  segment.set_stop_request(stop);

  bool in_contact = false;
  for (const Line& line : lines) {
    if (stopped()) {
      out.stopped = true;
      break;
    }
    const std::vector<RowWaypoint> waypoints =
        segment_line(fit, line.x0_mm, line.y0_mm, line.x1_mm, line.y1_mm, depth, options.segments);
    // Onto the line: a short move in contact from the previous line's end, else down from clear.
    if (in_contact) {
      if (auto s = rig.stage.move_to(mm_point(waypoints.front()), slide_feed); !s) return fail(s.error());
    } else {
      if (auto s = put_down(waypoints.front()); !s) return fail(s.error());
      in_contact = true;
    }
    ContinuousLine result;
    result.index = line.index;
    for (std::size_t k = 0; k + 1 < waypoints.size(); ++k) {
      const RowWaypoint& a = waypoints[k];
      const RowWaypoint& b = waypoints[k + 1];
      const core::Vector3 normal = fit.normal_S(0.5 * (a.x_mm + b.x_mm), 0.5 * (a.y_mm + b.y_mm));
      auto slid = segment.slide(mm_point(b), slide_feed, normal);
      if (!slid) return fail(slid.error());
      ++result.segments;
      result.readings.insert(result.readings.end(), slid->readings.begin(), slid->readings.end());
      if (slid->stopped) {
        out.stopped = true;
        break;
      }
      if (slid->over_limit) {
        result.over_limit = true;
        if (auto s = lift(); !s) return fail(s.error());
        in_contact = false;
        if (config.probe.on_safety_limit == SafetyPolicy::kAbort) out.aborted = true;
        break;
      }
    }
    out.lines.push_back(std::move(result));
    if (out.stopped || out.aborted) break;
  }
  if (auto s = lift(); !s) return s.error();
  out.duration_s = seconds(rig.clock.now() - started);
  return out;
}

ContinuousBins bin_continuous(const ContinuousResult& result, const FieldGeometry& grid, double bin_mm,
                              double depth_mm) {
  if (!(depth_mm > 0.0)) throw std::invalid_argument(fmt::format("bin_continuous: depth {} mm", depth_mm));
  ContinuousBins bins{ReadingBins(grid, bin_mm, result.axis), ReadingBins(grid, bin_mm, result.axis)};
  for (const ContinuousLine& line : result.lines) {
    for (const SlidingReading& r : line.readings) {
      const core::Vector3 p = core::m_to_mm(r.p_SO_S);
      bins.stiffness.add(p.x(), p.y(), r.normal_N / depth_mm);
      if (r.normal_N > 0.0) bins.friction_ratio.add(p.x(), p.y(), r.friction_N / r.normal_N);
    }
  }
  return bins;
}

}  // namespace palp::mapping

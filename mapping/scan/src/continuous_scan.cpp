#include "palp/mapping/scan/continuous_scan.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <Eigen/SVD>

#include "clock_seconds.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"
#include "palp/mapping/scan/planner.hpp"

namespace palp::mapping {
namespace {

using devices::Expected;
using devices::Status;

using detail::seconds;

core::Vector3 mm_point(const RowWaypoint& w) { return core::mm_to_m(core::Vector3(w.x_mm, w.y_mm, w.z_mm)); }

// One line of the grid along the row axis, in the serpentine direction; ends in the region's
// coordinates (the sample's with a registration) and on the stage.
struct Line {
  int index = 0;
  Array2 from{}, to{};            // region coordinates, mm
  Array2 from_S_mm{}, to_S_mm{};  // stage, mm
};

std::vector<Line> grid_lines(const RegionConfig& region, const CalibrationConfig& calibration, RowAxis axis) {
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

// The direction in S of the region's axis (unit): the stage's own without a registration.
core::Vector3 region_axis_S(const CalibrationConfig& calibration, double dx, double dy) {
  const Array2 o = stage_xy_mm(calibration, 0.0, 0.0);
  const Array2 e = stage_xy_mm(calibration, dx, dy);
  return core::Vector3(e[0] - o[0], e[1] - o[1], 0.0).normalized();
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
                      const core::Matrix3& R_BS, const core::Vector3& normal_S, const core::Vector3& x_axis_S,
                      const core::Vector3& y_axis_S) {
  const auto gain = [&](const core::Vector3& axis_S) {
    const core::Vector3 t_S = (axis_S - axis_S.dot(normal_S) * normal_S).normalized();
    return sliding_noise_gain(params, psi, R_BS * normal_S, R_BS * t_S);
  };
  return gain(y_axis_S) < gain(x_axis_S) ? RowAxis::kY : RowAxis::kX;
}

ContinuousOptions continuous_options(const ScanConfig& config) {
  ContinuousOptions o;
  o.speed_mm_per_s = config.continuous.speed_mm_per_s;
  o.bin_mm = config.continuous.bin_mm;
  o.registration.registration_step_mm = config.continuous.registration_step_mm;
  o.segments.max_depth_error_mm = config.continuous.max_depth_error_mm;
  return o;
}

Expected<ContinuousResult> run_continuous(const ScanConfig& config, Rig rig, const core::Configuration& psi,
                                          const ContinuousOptions& options, const std::atomic<bool>* stop,
                                          const ContinuousResume& resume, const ContinuousHooks& hooks) {
  options.validate();
  const auto started = rig.clock.now();
  const auto stopped = [&] {
    return (stop != nullptr && stop->load()) || (hooks.hold_stop != nullptr && hooks.hold_stop->load());
  };
  const auto clock_s = [&] { return seconds(rig.clock.now()); };
  std::optional<SurfaceRegistration> registered;
  const bool stored_whole =
      !resume.contacts.empty() &&
      resume.contacts.size() == static_cast<std::size_t>(registration_lattice_points(
                                    config.region.size_mm, options.registration.registration_step_mm));
  if (stored_whole) {
    registered = fit_registration(resume.contacts, config.probe.search_range_mm);
  } else {
    auto surface =
        register_surface(config, rig, psi, options.registration, stop, resume.contacts, hooks.on_contact);
    if (!surface) return surface.error();
    registered = std::move(*surface);
  }
  ContinuousResult out{.surface = std::move(*registered), .axis = RowAxis::kX, .lines = {}};
  out.registration_s = out.surface.elapsed_s;
  const FittedSurface& fit = out.surface.surface;

  const core::Matrix3 R_BS = config.geometry.R_BS();
  const CalibrationConfig& calibration = config.calibration;
  const Array2 centre = stage_xy_mm(calibration, config.region.origin_mm[0] + 0.5 * config.region.size_mm[0],
                                    config.region.origin_mm[1] + 0.5 * config.region.size_mm[1]);
  out.axis = resume.axis
                 ? *resume.axis
                 : best_row_axis(config.robot.parameters, psi, R_BS, fit.normal_S(centre[0], centre[1]),
                                 region_axis_S(calibration, 1.0, 0.0), region_axis_S(calibration, 0.0, 1.0));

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
    // The failure is the error to report; a lift that fails too is told apart.
    if (auto s = lift(); !s && hooks.on_lift_failed) hooks.on_lift_failed(s.error());
    return e;
  };
  // A hook's exception (a storage failure) leaves the tip out of the sample before it goes on.
  const auto tell = [&](const auto& hook, const auto&... args) {
    if (!hook) return;
    try {
      hook(args...);
    } catch (...) {
      (void)lift();
      throw;
    }
  };
  if (!stored_whole) tell(hooks.on_registered, out.surface, out.axis);

  std::vector<Line> lines = grid_lines(config.region, calibration, out.axis);
  std::erase_if(lines, [&](const Line& l) { return resume.done_lines.contains(l.index); });
  if (lines.empty()) {
    out.duration_s = seconds(rig.clock.now() - started);
    return out;
  }
  // The baseline out of contact at psi, above the first line's start, as a probe's tare.
  std::optional<core::Vector3> tare;
  {
    if (auto s = clear_above(lines.front().from_S_mm[0], lines.front().from_S_mm[1]); !s)
      return fail(s.error());
    auto tau = rig.robot.read_tau(config.tare.readings);
    if (!tau) return fail(tau.error());
    tare = tau->tau_N;
  }
  SlidingOptions sliding = options.sliding;
  sliding.safety_force_limit_N = core::grams_to_newtons(config.probe.safety_force_limit_g);
  SlidingSegment segment(rig, config.robot.parameters, psi, R_BS, tare, sliding);
  segment.set_stop_request(stop);
  segment.set_hold_stop(hooks.hold_stop);

  bool in_contact = false;
  int previous = -2;
  for (const Line& line : lines) {
    if (hooks.pause != nullptr && hooks.pause->load() && !stopped()) {
      if (in_contact) {
        if (auto s = lift(); !s) return fail(s.error());
        in_contact = false;
      }
      tell(hooks.on_pause, true);
      // An operator's pause has no deadline; the stop request (or a signal setting it) ends it.
      while (hooks.pause->load() && !stopped()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (!stopped()) tell(hooks.on_pause, false);
    }
    if (stopped()) {
      out.stopped = true;
      break;
    }
    const std::vector<RowWaypoint> waypoints = segment_line(
        fit, line.from_S_mm[0], line.from_S_mm[1], line.to_S_mm[0], line.to_S_mm[1], depth, options.segments);
    // Onto the line: a short move in contact from the neighbouring line's end, else down from
    // clear (after a skipped, stored or lifted line).
    if (in_contact && line.index == previous + 1) {
      if (auto s = rig.stage.move_to(mm_point(waypoints.front()), slide_feed); !s) return fail(s.error());
    } else {
      if (in_contact) {
        if (auto s = lift(); !s) return fail(s.error());
      }
      if (auto s = put_down(waypoints.front()); !s) return fail(s.error());
      in_contact = true;
    }
    previous = line.index;
    ContinuousLine result;
    result.index = line.index;
    result.axis = out.axis;
    result.started_s = clock_s();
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
        result.stopped = true;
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
    result.finished_s = clock_s();
    if (!result.stopped) tell(hooks.on_line, result);
    out.lines.push_back(std::move(result));
    if (out.stopped || out.aborted) break;
  }
  if (auto s = lift(); !s) return s.error();
  out.duration_s = seconds(rig.clock.now() - started);
  return out;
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
      registration_lattice(config.region, calibration, options.registration);
  e.lattice_points = static_cast<int>(lattice.size());
  const double search_s = contact_search_s(config);
  const double lift_s = trapezoidal_move_s(probe.clearance_mm, z_rate, z_accel);
  for (std::size_t i = 0; i < lattice.size(); ++i) {
    if (i > 0) {
      e.registration_s += stage_move_s({lattice[i - 1].stage_x_mm, lattice[i - 1].stage_y_mm, 0.0},
                                       {lattice[i].stage_x_mm, lattice[i].stage_y_mm, 0.0}, stage, rapid);
    }
    e.registration_s += search_s + lift_s;
  }
  e.tare_s = config.tare.readings * reading_s;

  const core::Matrix3 R_BS = config.geometry.R_BS();
  const core::Vector3 normal_S = R_BS.transpose() * config.geometry.contact_normal_B;
  e.axis = best_row_axis(config.robot.parameters, psi, R_BS, normal_S, region_axis_S(calibration, 1.0, 0.0),
                         region_axis_S(calibration, 0.0, 1.0));
  const std::vector<Line> lines = grid_lines(config.region, calibration, e.axis);
  e.lines = static_cast<int>(lines.size());
  const double slide_feed = std::min(core::per_s_to_per_min(options.speed_mm_per_s),
                                     std::min(stage.max_rate_mm_per_min[0], stage.max_rate_mm_per_min[1]));
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const Line& l = lines[i];
    e.sliding_s += stage_move_s({l.from_S_mm[0], l.from_S_mm[1], 0.0}, {l.to_S_mm[0], l.to_S_mm[1], 0.0},
                                stage, slide_feed);
    if (i + 1 < lines.size()) {
      const Line& n = lines[i + 1];
      e.line_changes_s += stage_move_s({l.to_S_mm[0], l.to_S_mm[1], 0.0},
                                       {n.from_S_mm[0], n.from_S_mm[1], 0.0}, stage, slide_feed);
    }
  }
  // Down onto the first line and up from the last.
  e.line_changes_s += trapezoidal_move_s(probe.clearance_mm + probe.depth_mm, approach, z_accel) + lift_s;
  e.total_s = e.registration_s + e.tare_s + e.sliding_s + e.line_changes_s;
  return e;
}

std::vector<storage::ReadingRecord> reading_records(const ContinuousLine& line,
                                                    const CalibrationConfig& calibration) {
  std::vector<storage::ReadingRecord> out;
  out.reserve(line.readings.size());
  for (const SlidingReading& r : line.readings) {
    storage::ReadingRecord rec;
    rec.line_index = line.index;
    rec.time_s = seconds(r.time);
    const core::Vector3 p = core::m_to_mm(r.p_SO_S);
    rec.stage_x_mm = p.x();
    rec.stage_y_mm = p.y();
    rec.stage_z_mm = p.z();
    const Array2 k = scan_xy_mm(calibration, p.x(), p.y());
    rec.x_mm = k[0];
    rec.y_mm = k[1];
    for (int i = 0; i < 3; ++i) {
      rec.tau_g[static_cast<std::size_t>(i)] = core::newtons_to_grams(r.tau_N(i));
      rec.force_n[static_cast<std::size_t>(i)] = r.F_T_B(i);
    }
    rec.normal_force_n = r.normal_N;
    rec.friction_force_n = r.friction_N;
    rec.residual = r.residual;
    rec.flags = r.held ? storage::sample_flags::kFeedHold : 0u;
    out.push_back(rec);
  }
  return out;
}

ContinuousBins bin_readings(std::span<const storage::ReadingRecord> readings, const FieldGeometry& grid,
                            double bin_mm, double depth_mm, RowAxis axis) {
  if (!(depth_mm > 0.0)) throw std::invalid_argument(fmt::format("bin_readings: depth {} mm", depth_mm));
  ContinuousBins bins{ReadingBins(grid, bin_mm, axis), ReadingBins(grid, bin_mm, axis)};
  for (const storage::ReadingRecord& r : readings) {
    if (r.flags != 0) continue;
    bins.stiffness.add(r.x_mm, r.y_mm, r.normal_force_n / depth_mm);
    if (r.normal_force_n > 0.0)
      bins.friction_ratio.add(r.x_mm, r.y_mm, r.friction_force_n / r.normal_force_n);
  }
  return bins;
}

ContinuousBins bin_continuous(const ContinuousResult& result, const FieldGeometry& grid, double bin_mm,
                              double depth_mm, const CalibrationConfig& calibration) {
  std::vector<storage::ReadingRecord> all;
  for (const ContinuousLine& line : result.lines) {
    auto records = reading_records(line, calibration);
    all.insert(all.end(), records.begin(), records.end());
  }
  return bin_readings(all, grid, bin_mm, depth_mm, result.axis);
}

}  // namespace palp::mapping

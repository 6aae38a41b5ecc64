#include "line_strategy.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "palp/core/notation.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/scan/plan/planner.hpp"

namespace palp::scan::detail {
namespace {

using rig::detail::seconds;
using storage::EventLevel;

core::Vector3 mm_point(const field::RowWaypoint& w) {
  return core::mm_to_m(core::Vector3(w.x_mm, w.y_mm, w.z_mm));
}

field::RowAxis axis_from_string(const std::string& text) {
  return text == "y" ? field::RowAxis::kY : field::RowAxis::kX;
}

// The lines a continuous scan of `region` slides (one per grid column for lines along y, one per
// grid row for lines along x).
int line_count(const RegionConfig& region, field::RowAxis axis) {
  return axis == field::RowAxis::kY ? region.nx() : region.ny();
}

const char* kind_name(field::SurfaceKind kind) {
  return kind == field::SurfaceKind::kPlane ? "plane" : "thin-plate spline";
}

}  // namespace

void LineStrategy::resume(SessionRun& run) {
  const auto contacts = run.repository.list_surface_contacts(run.scan_id);
  stored_contacts_ = lattice_of(contacts);
  contacts_stored_ = contacts.size();
  lattice_points_ = static_cast<long long>(registration_points(run.config.region, run.config.calibration,
                                                               continuous_options(run.config).registration,
                                                               stored_contacts_)
                                               .size());
  const auto stored_lines = run.repository.list_lines(run.scan_id);
  for (const auto& l : stored_lines) {
    done_lines_.insert(l.line_index);
    readings_ += l.reading_count;
  }
  if (!stored_lines.empty()) stored_axis_ = axis_from_string(stored_lines.front().axis);
  if (static_cast<long long>(contacts.size()) == lattice_points_) {
    run.log(EventLevel::kInfo, "resume",
            fmt::format("resuming with the stored registration ({} lattice points) and {} stored line{}",
                        contacts.size(), stored_lines.size(), stored_lines.size() == 1 ? "" : "s"));
  } else if (!contacts.empty()) {
    run.log(EventLevel::kInfo, "resume",
            fmt::format("resuming the registration: {} of {} lattice contacts stored, searching the other {}",
                        contacts.size(), lattice_points_,
                        lattice_points_ - static_cast<long long>(contacts.size())));
  }
  ScanProgress& progress = run.progress;
  progress.counts_lines = true;
  progress.done = static_cast<int>(stored_lines.size());
  progress.done_at_start = progress.done;
  progress.readings = readings_;
  if (stored_axis_) progress.planned = line_count(run.config.region, *stored_axis_);
}

devices::Expected<StepEnd> LineStrategy::prepare(SessionRun& run) {
  const ScanConfig& config = run.config;
  options_ = continuous_options(config);
  options_.validate();
  started_ = run.rig.clock.now();
  const bool stored_whole =
      !stored_contacts_.empty() && static_cast<long long>(stored_contacts_.size()) == lattice_points_;
  try {
    if (stored_whole) {
      surface_ = fit_registration(stored_contacts_, config.probe.search_range_mm, &config.region,
                                  &config.calibration, &options_.registration);
    } else {
      const ContactFound on_contact = [&](std::size_t index, const LatticeContact& c) {
        // Committed before the next search starts: a kill loses at most the search in progress.
        run.repository.insert_surface_contact(run.scan_id, contact_record(index, c));
        ++contacts_stored_;
      };
      auto surface = register_surface(config, run.rig, run.psi, options_.registration, &run.stop,
                                      stored_contacts_, on_contact);
      if (!surface) return surface.error();
      surface_ = std::move(*surface);
    }
  } catch (const SurfaceRegistrationFailed& e) {
    // The registration retracted the tip; the scan cannot go on, nor be resumed as it is.
    run.log(EventLevel::kError, "registration", e.what());
    failure_ = e.what();
    return StepEnd::kNoSurface;
  }
  const field::FittedSurface& fit = surface_->surface;
  const CalibrationConfig& calibration = config.calibration;
  const Array2 centre = stage_xy_mm(calibration, config.region.origin_mm[0] + 0.5 * config.region.size_mm[0],
                                    config.region.origin_mm[1] + 0.5 * config.region.size_mm[1]);
  axis_ = stored_axis_
              ? *stored_axis_
              : best_row_axis(config.robot.parameters, run.psi, config.geometry.R_BS(),
                              fit.normal_S(centre[0], centre[1]), region_axis_S(calibration, 1.0, 0.0),
                              region_axis_S(calibration, 0.0, 1.0));
  const core::Vector3 rates = run.rig.stage.max_rate_mm_per_min();
  travel_feed_ = std::min(rates(0), rates(1));
  slide_feed_ = std::min(core::per_s_to_per_min(options_.speed_mm_per_s), travel_feed_);
  if (!stored_whole) log_registration(run);

  lines_ = planned_lines(config.region, calibration, axis_);
  std::erase_if(lines_, [&](const PlannedLine& l) { return done_lines_.contains(l.index); });
  if (lines_.empty()) return StepEnd::kDone;
  // The baseline out of contact at psi, above the first line's start, as a probe's tare.
  if (auto s = clear_above(run, lines_.front().from_S_mm[0], lines_.front().from_S_mm[1]); !s)
    return s.error();
  SlidingOptions sliding = options_.sliding;
  sliding.safety_force_limit_N = core::grams_to_newtons(config.probe.safety_force_limit_g);
  sliding.stage = config.stage;
  segment_ = std::make_unique<SlidingSegment>(run.rig, config.robot.parameters, run.psi,
                                              config.geometry.R_BS(), std::nullopt, sliding);
  if (auto s = take_tare(run); !s) return s.error();
  segment_->set_stop_request(&run.stop);
  segment_->set_hold_stop(&run.hold_stop);
  return StepEnd::kDone;
}

void LineStrategy::log_registration(SessionRun& run) {
  const SurfaceRegistration& surface = *surface_;
  const field::FittedSurface& fit = surface.surface;
  const RegistrationAccuracy accuracy = registration_accuracy(surface);
  const bool fitted = run.config.probe.method == ProbeMethod::kCurve;
  std::string contacts = "contacts at the threshold crossing (probe.method = \"threshold\")";
  if (fitted) {
    contacts = "contacts fitted to force-indentation curves (probe.method = \"curve\")";
    if (accuracy.contact_sigma_median_mm) {
      contacts += fmt::format(", their stated sigma median {:.3f} mm, max {:.3f} mm",
                              *accuracy.contact_sigma_median_mm, *accuracy.contact_sigma_max_mm);
    }
  }
  std::string coarse;
  if (surface.coarse) {
    const PlaneCheck& check = *surface.coarse;
    const double tolerance_mm = run.config.continuous.max_depth_error_mm;
    coarse = check.on_plane
                 ? fmt::format(
                       "; the coarse lattice's {} contacts lie on one plane (within {:.3f} mm, "
                       "continuous.max_depth_error_mm = {:g} or 3 sigmas): the plane is the surface",
                       check.contacts, check.max_residual_mm, tolerance_mm)
                 : fmt::format(
                       "; the coarse lattice's contacts do not lie on one plane within "
                       "continuous.max_depth_error_mm = {:g} mm (or 3 sigmas): the full lattice searched",
                       tolerance_mm);
  }
  run.log(EventLevel::kInfo, "registration",
          fmt::format("{} of {} lattice points found contact ({} searched this run), {}{}; {} fit, the "
                      "contacts' residual to it rms {:.3f} mm, max {:.3f} mm; lines along {}",
                      surface.contacts(), surface.lattice.size(), surface.searched, contacts, coarse,
                      kind_name(fit.kind()), accuracy.residual_rms_mm, accuracy.residual_max_mm,
                      to_string(axis_)));
  if (surface.coarse && surface.coarse->left_out) {
    const LatticeContact& c = surface.lattice[*surface.coarse->left_out];
    run.log(
        EventLevel::kWarning, "flagged",
        fmt::format("registration point ({:g}, {:g}) mm: its contact lies {:.3f} mm {} the plane through the "
                    "others, left out of it (a stiff inclusion under a shallow layer fits a deeper contact; "
                    "continuous.registration = \"lattice\" follows it instead)",
                    c.x_mm, c.y_mm, std::abs(surface.coarse->left_out_mm),
                    surface.coarse->left_out_mm > 0.0 ? "below" : "above"));
  }
  for (const LatticeContact& c : surface.lattice) {
    if (c.no_contact() && c.too_noisy) {
      run.log(EventLevel::kWarning, "flagged",
              fmt::format("registration point ({:g}, {:g}) mm: its curve was too noisy to fit a contact; "
                          "left out of the fit",
                          c.x_mm, c.y_mm));
    } else if (c.no_contact()) {
      run.log(EventLevel::kWarning, "flagged",
              fmt::format("registration point ({:g}, {:g}) mm found no contact within probe.search_range_mm; "
                          "left out of the fit",
                          c.x_mm, c.y_mm));
    }
  }
  run.progress.planned = line_count(run.config.region, axis_);
  run.tell_progress();
}

bool LineStrategy::next(SessionRun& /*run*/) {
  if (next_line_ >= lines_.size()) return false;
  ++next_line_;
  return true;
}

devices::Status LineStrategy::rise_above_surface(SessionRun& run, double gap_mm) {
  auto p = run.rig.stage.position_m();
  if (!p) return p.error();
  const core::Vector3 p_mm = core::m_to_mm(*p);
  const double z = surface_->surface.height_mm(p_mm.x(), p_mm.y()) - gap_mm;
  return run.rig.stage.move_to(core::mm_to_m(core::Vector3(p_mm.x(), p_mm.y(), std::min(p_mm.z(), z))),
                               travel_feed_);
}

devices::Status LineStrategy::lift(SessionRun& run) {
  auto s = rise_above_surface(run, run.config.probe.clearance_mm);
  if (s) hovering_ = false;
  return s;
}

devices::Status LineStrategy::take_tare(SessionRun& run) {
  const double before_s = seconds(run.rig.clock.now());
  auto tau = run.rig.robot.read_tau(options_.tare_readings);
  if (!tau) return tau.error();
  tare_tau_N_ = tau->tau_N;
  tare_time_s_ = 0.5 * (before_s + seconds(run.rig.clock.now()));
  tare_stale_ = false;
  segment_->set_tare(tare_tau_N_);
  return devices::Done{};
}

devices::Status LineStrategy::hover_and_retare(SessionRun& run, ContinuousLine& line) {
  if (auto s = rise_above_surface(run, kHoverGapMm); !s) return s;
  in_contact_ = false;
  hovering_ = true;
  const core::Vector3 start_tau_N = tare_tau_N_;
  const double start_s = tare_time_s_;
  if (auto s = take_tare(run); !s) return s;
  // The drift between two baselines tare_interval_s apart is close to linear: the simulator's
  // (2 g, a 600 s period) bends from a line by 0.025 g in 30 s, a thirtieth of a 64-reading
  // baseline's own noise (0.7 g per cell). The lines stored since the last
  // baseline keep it: interpolating needs the next, and a line is stored as it ends.
  const double span_s = tare_time_s_ - start_s;
  for (SlidingReading& r : line.readings) {
    const double w = span_s > 0.0 ? std::clamp((seconds(r.time) - start_s) / span_s, 0.0, 1.0) : 1.0;
    segment_->resense(r, start_tau_N + w * (tare_tau_N_ - start_tau_N));
  }
  return devices::Done{};
}

devices::Status LineStrategy::clear_above(SessionRun& run, double x_mm, double y_mm) {
  if (auto s = lift(run); !s) return s;
  const double z_clear = surface_->surface.height_mm(x_mm, y_mm) - run.config.probe.clearance_mm;
  return run.rig.stage.move_to(core::mm_to_m(core::Vector3(x_mm, y_mm, z_clear)), travel_feed_);
}

devices::Status LineStrategy::put_down(SessionRun& run, const field::RowWaypoint& w) {
  if (auto s = clear_above(run, w.x_mm, w.y_mm); !s) return s;
  if (tare_stale_) {
    if (auto s = take_tare(run); !s) return s;
  }
  tare_stale_ = true;
  return descend_onto(run, w);
}

devices::Status LineStrategy::hop_down(SessionRun& run, const field::RowWaypoint& w) {
  hovering_ = false;
  tare_stale_ = true;
  return descend_onto(run, w);
}

devices::Status LineStrategy::descend_onto(SessionRun& run, const field::RowWaypoint& w) {
  const double z_hover = surface_->surface.height_mm(w.x_mm, w.y_mm) - kHoverGapMm;
  if (auto s = run.rig.stage.move_to(core::mm_to_m(core::Vector3(w.x_mm, w.y_mm, z_hover)), travel_feed_); !s)
    return s;
  return run.rig.stage.move_to(mm_point(w), run.config.probe.approach_feed_mm_per_min);
}

devices::Expected<StepEnd> LineStrategy::run_unit(SessionRun& run) {
  const ScanConfig& config = run.config;
  const PlannedLine& line = lines_[next_line_ - 1];
  const field::FittedSurface& fit = surface_->surface;
  const std::vector<field::RowWaypoint> waypoints =
      field::segment_line(fit, line.from_S_mm[0], line.from_S_mm[1], line.to_S_mm[0], line.to_S_mm[1],
                          config.probe.depth_mm, options_.segments);
  // Onto the line: a short move in contact from the neighbouring line's end, else down from
  // clear (after a skipped, stored or lifted line).
  if (in_contact_ && line.index == previous_ + 1) {
    if (auto s = run.rig.stage.move_to(mm_point(waypoints.front()), slide_feed_); !s) return s.error();
  } else if (hovering_ && line.index == previous_ + 1) {
    if (auto s = hop_down(run, waypoints.front()); !s) return s.error();
    in_contact_ = true;
  } else {
    if (in_contact_ || hovering_) {
      if (auto s = lift(run); !s) return s.error();
    }
    if (auto s = put_down(run, waypoints.front()); !s) return s.error();
    in_contact_ = true;
  }
  previous_ = line.index;
  ContinuousLine result;
  result.index = line.index;
  result.axis = axis_;
  result.started_s = seconds(run.rig.clock.now());
  bool aborted = false;
  for (std::size_t k = 0; k + 1 < waypoints.size(); ++k) {
    const field::RowWaypoint& a = waypoints[k];
    const field::RowWaypoint& b = waypoints[k + 1];
    const core::Vector3 normal = fit.normal_S(0.5 * (a.x_mm + b.x_mm), 0.5 * (a.y_mm + b.y_mm));
    auto slid = segment_->slide(mm_point(b), slide_feed_, normal);
    if (!slid) return slid.error();
    ++result.segments;
    result.readings.insert(result.readings.end(), slid->readings.begin(), slid->readings.end());
    if (slid->stopped) {
      result.stopped = true;
      break;
    }
    if (slid->over_limit) {
      result.over_limit = true;
      if (auto s = lift(run); !s) return s.error();
      in_contact_ = false;
      aborted = config.probe.on_safety_limit == SafetyPolicy::kAbort;
      break;
    }
  }
  result.finished_s = seconds(run.rig.clock.now());
  if (result.stopped) return StepEnd::kStopped;  // slid again on resume
  if (!result.over_limit && result.finished_s - tare_time_s_ >= options_.tare_interval_s) {
    if (auto s = hover_and_retare(run, result); !s) return s.error();
  }
  store_line(run, result);
  if (aborted) {
    run.log(EventLevel::kError, "safety",
            fmt::format("force above {} g while sliding: scan aborted", config.probe.safety_force_limit_g));
    return StepEnd::kSafetyAbort;
  }
  return StepEnd::kDone;
}

void LineStrategy::store_line(SessionRun& run, const ContinuousLine& line) {
  const ScanConfig& config = run.config;
  storage::LineRecord record;
  record.scan_id = run.scan_id;
  record.line_index = line.index;
  record.segments = line.segments;
  record.started_s = line.started_s;
  record.finished_s = line.finished_s;
  const auto rows = reading_records(line, config.calibration);
  int held = 0;
  for (const auto& r : rows) held += (r.flags & storage::sample_flags::kFeedHold) != 0 ? 1 : 0;
  if (line.over_limit) record.flags |= storage::sample_flags::kSafetyLimit;
  if (held > 0) record.flags |= storage::sample_flags::kFeedHold;
  record.axis = to_string(line.axis);
  ScanProgress& progress = run.progress;
  if (progress.planned == 0) progress.planned = line_count(config.region, line.axis);
  run.repository.insert_line(record, rows);  // the line and its readings, one transaction
  readings_ += static_cast<std::int64_t>(rows.size());
  ++slid_;
  if (line.over_limit) {
    run.log(
        EventLevel::kWarning, "safety",
        fmt::format("line {}: force above {} g: halted, the tip lifted clear, the rest of the line skipped",
                    line.index, config.probe.safety_force_limit_g));
  }
  if (held > 0) {
    run.log(EventLevel::kWarning, "flagged",
            fmt::format("line {}: {} reading{} taken during a feed hold, left out of the map", line.index,
                        held, held == 1 ? "" : "s"));
  }
  progress.done += 1;
  progress.readings = readings_;
  progress.flags = record.flags;
  run.tell_progress();
}

devices::Status LineStrategy::finish(SessionRun& run) {
  devices::Status lifted = devices::Done{};
  if (!lines_.empty()) lifted = lift(run);
  duration_s_ = seconds(run.rig.clock.now() - started_);
  return lifted;
}

devices::Status LineStrategy::retract(SessionRun& run, Why why) {
  // Before the surface is fitted there is nothing to lift clear of: the registration retracts
  // the tip itself.
  if (!surface_) return devices::Done{};
  if (why == Why::kPause && !in_contact_ && !hovering_) return devices::Done{};
  auto s = lift(run);
  if (s) in_contact_ = false;
  return s;
}

std::string LineStrategy::paused_message() const { return "paused by the operator; the tip is lifted clear"; }

std::string LineStrategy::retract_failed_message() const {
  return ": the lift failed; the tip may still be on the sample";
}

std::string LineStrategy::stopped_message(bool /*in_unit*/) const {
  if (surface_) return "stopped by the operator; the line in progress is slid again on resume";
  // A device wait the stop ended in the registration: run again on resume unless it was stored.
  return fmt::format(
      "stopped by the operator during the registration; {} of {} lattice contacts are stored and a resume "
      "searches only the rest",
      contacts_stored_, lattice_points_);
}

std::string LineStrategy::held_in_unit_note() const { return {}; }

std::string LineStrategy::complete_message() const {
  return fmt::format("{} lines, {} readings, {:.1f} s", slid_ + static_cast<int>(done_lines_.size()),
                     readings_, duration_s_);
}

void LineStrategy::report(ScanResult& result) const {
  result.probed_this_run = slid_;
  result.total_samples = static_cast<int>(readings_);
  if (surface_) result.registration_s = surface_->elapsed_s;
  result.failure = failure_;
}

}  // namespace palp::scan::detail

#include "palp/mapping/scan/session/continuous_session.hpp"

#include <chrono>
#include <exception>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "palp/core/notation.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/scan/probe/hold_watch.hpp"
#include "palp/mapping/scan/session/continuous_scan.hpp"
#include "palp/storage/storage_error.hpp"
#include "session_device_hooks.hpp"

namespace palp::scan {
namespace {

using storage::EventLevel;

using rig::detail::elapsed_s;

field::RowAxis axis_from_string(const std::string& text) {
  return text == "y" ? field::RowAxis::kY : field::RowAxis::kX;
}

storage::SurfaceContactRecord contact_record(std::size_t index, const LatticeContact& c) {
  storage::SurfaceContactRecord r;
  r.point_order = static_cast<int>(index);
  r.ix = c.ix;
  r.iy = c.iy;
  r.x_mm = c.x_mm;
  r.y_mm = c.y_mm;
  r.stage_x_mm = c.stage_x_mm;
  r.stage_y_mm = c.stage_y_mm;
  r.contact_z_mm = c.contact_z_mm.value_or(storage::kMissing);
  return r;
}

std::vector<LatticeContact> lattice_of(const std::vector<storage::SurfaceContactRecord>& records) {
  std::vector<LatticeContact> out;
  out.reserve(records.size());
  for (const auto& r : records) {
    // Stored one by one in the lattice's order: the rows are its first points, none missing.
    if (r.point_order != static_cast<int>(out.size())) {
      throw std::invalid_argument(fmt::format(
          "scan {}: stored registration contact {} follows {} contacts; the stored lattice has a gap",
          r.scan_id, r.point_order, out.size()));
    }
    LatticeContact c;
    c.ix = r.ix;
    c.iy = r.iy;
    c.x_mm = r.x_mm;
    c.y_mm = r.y_mm;
    c.stage_x_mm = r.stage_x_mm;
    c.stage_y_mm = r.stage_y_mm;
    if (std::isfinite(r.contact_z_mm)) c.contact_z_mm = r.contact_z_mm;
    out.push_back(c);
  }
  return out;
}

const char* kind_name(field::SurfaceKind kind) {
  return kind == field::SurfaceKind::kPlane ? "plane" : "thin-plate spline";
}

}  // namespace

int continuous_line_count(const RegionConfig& region, field::RowAxis axis) {
  return axis == field::RowAxis::kY ? region.nx() : region.ny();
}

ContinuousSession::ContinuousSession(const ScanConfig& config, rig::Rig rig, storage::Repository& repository,
                                     std::int64_t scan_id)
    : SessionCore(config, rig, repository, scan_id) {}

ScanResult ContinuousSession::run(ScanStart& start, const std::atomic<bool>& stop,
                                  const ProgressCallback& on_progress) {
  return run(start.psi, stop, on_progress);
}

ScanResult ContinuousSession::run(const core::Configuration& psi, const std::atomic<bool>& stop,
                                  const ProgressCallback& on_progress) {
  ScanResult result;
  const double t0 = elapsed_s(rig_.clock);

  ContinuousResume resume;
  const auto contacts = repository_.list_surface_contacts(scan_id_);
  resume.contacts = lattice_of(contacts);
  const long long lattice_points = registration_lattice_points(
      config_.region.size_mm, continuous_options(config_).registration.registration_step_mm);
  const auto stored_lines = repository_.list_lines(scan_id_);
  std::int64_t readings = 0;
  for (const auto& l : stored_lines) {
    resume.done_lines.insert(l.line_index);
    readings += l.reading_count;
  }
  if (!stored_lines.empty()) resume.axis = axis_from_string(stored_lines.front().axis);
  if (static_cast<long long>(contacts.size()) == lattice_points) {
    log(EventLevel::kInfo, "resume",
        fmt::format("resuming with the stored registration ({} lattice points) and {} stored line{}",
                    contacts.size(), stored_lines.size(), stored_lines.size() == 1 ? "" : "s"));
  } else if (!contacts.empty()) {
    log(EventLevel::kInfo, "resume",
        fmt::format("resuming the registration: {} of {} lattice contacts stored, searching the other {}",
                    contacts.size(), lattice_points,
                    lattice_points - static_cast<long long>(contacts.size())));
  }
  repository_.set_status(scan_id_, storage::ScanStatus::kRunning);

  const detail::HoldEventLog::Log log_to = [this](storage::EventLevel level, const std::string& kind,
                                                  const std::string& message) { log(level, kind, message); };
  const auto end_with = [&](ScanEnd end, const devices::DeviceError* error) {
    detail::end_run_short(result, end, error, log_to, repository_, scan_id_);
  };
  auto set = rig_.robot.set_configuration(psi);
  if (!set) {
    end_with(ScanEnd::kDeviceFailure, &set.error());
    result.total_samples = static_cast<int>(readings);
    return result;
  }
  log(EventLevel::kInfo, "configuration",
      fmt::format("holding theta_L = {:.2f} deg, delta = {:.2f} deg", core::rad_to_deg(psi.theta_L_rad),
                  core::rad_to_deg(psi.delta_rad)));

  ScanProgress progress;
  progress.counts_lines = true;
  progress.done = static_cast<int>(stored_lines.size());
  progress.done_at_start = progress.done;
  progress.readings = readings;
  if (resume.axis) progress.planned = continuous_line_count(config_.region, *resume.axis);
  detail::HoldEventLog hold_log(log_to);
  HoldWatch watch(rig_.clock, config_.scan.max_hold_s, [&](bool held, double held_for_s) {
    progress.paused = held;
    progress.physical_elapsed_s = elapsed_s(rig_.clock) - t0;
    hold_log.told(held, held_for_s);
    if (on_progress) on_progress(progress);
  });
  const auto raise_hold_log_failure = [&] { hold_log.raise_pending(); };

  ContinuousHooks hooks;
  hooks.hold_stop = &watch.too_long();
  hooks.pause = pause_;
  hooks.on_pause = [&](bool paused) {
    if (paused) {
      log(EventLevel::kInfo, "pause", "paused by the operator; the tip is lifted clear");
    } else {
      log(EventLevel::kInfo, "resume", "resumed by the operator");
    }
  };
  bool registered = static_cast<long long>(contacts.size()) == lattice_points;
  std::size_t contacts_stored = contacts.size();
  hooks.on_contact = [&](std::size_t index, const LatticeContact& c) {
    // Committed before the next search starts: a kill loses at most the search in progress.
    repository_.insert_surface_contact(scan_id_, contact_record(index, c));
    ++contacts_stored;
  };
  hooks.on_registered = [&](const SurfaceRegistration& surface, field::RowAxis axis) {
    raise_hold_log_failure();
    registered = true;
    const field::FittedSurface& fit = surface.surface;
    log(EventLevel::kInfo, "registration",
        fmt::format("{} of {} lattice points found contact ({} searched this run); {} fit, residual rms "
                    "{:.3f} mm, max {:.3f} mm; lines along {}",
                    surface.contacts(), surface.lattice.size(), surface.searched, kind_name(fit.kind()),
                    fit.residual_rms_mm(), fit.residual_max_mm(), to_string(axis)));
    for (const LatticeContact& c : surface.lattice) {
      if (c.no_contact()) {
        log(EventLevel::kWarning, "flagged",
            fmt::format("registration point ({:g}, {:g}) mm found no contact within probe.search_range_mm; "
                        "left out of the fit",
                        c.x_mm, c.y_mm));
      }
    }
    progress.planned = continuous_line_count(config_.region, axis);
    progress.physical_elapsed_s = elapsed_s(rig_.clock) - t0;
    if (on_progress) on_progress(progress);
  };
  hooks.on_line = [&](const ContinuousLine& line) {
    raise_hold_log_failure();
    storage::LineRecord record;
    record.scan_id = scan_id_;
    record.line_index = line.index;
    record.segments = line.segments;
    record.started_s = line.started_s;
    record.finished_s = line.finished_s;
    const auto rows = reading_records(line, config_.calibration);
    int held = 0;
    for (const auto& r : rows) held += (r.flags & storage::sample_flags::kFeedHold) != 0 ? 1 : 0;
    if (line.over_limit) record.flags |= storage::sample_flags::kSafetyLimit;
    if (held > 0) record.flags |= storage::sample_flags::kFeedHold;
    record.axis = to_string(line.axis);
    if (progress.planned == 0) progress.planned = continuous_line_count(config_.region, line.axis);
    repository_.insert_line(record, rows);  // the line and its readings, one transaction
    readings += static_cast<std::int64_t>(rows.size());
    ++result.probed_this_run;
    if (line.over_limit) {
      log(EventLevel::kWarning, "safety",
          fmt::format("line {}: force above {} g: halted, the tip lifted clear, the rest of the line skipped",
                      line.index, config_.probe.safety_force_limit_g));
    }
    if (held > 0) {
      log(EventLevel::kWarning, "flagged",
          fmt::format("line {}: {} reading{} taken during a feed hold, left out of the map", line.index, held,
                      held == 1 ? "" : "s"));
    }
    progress.done += 1;
    progress.readings = readings;
    progress.paused = watch.held();
    progress.physical_elapsed_s = elapsed_s(rig_.clock) - t0;
    progress.flags = record.flags;
    if (on_progress) on_progress(progress);
  };

  hooks.on_lift_failed = [&](const devices::DeviceError& e) {
    result.retract_error = e;
    log(EventLevel::kWarning, "retract",
        fmt::format("{}: the lift failed; the tip may still be on the sample", e.describe()));
  };
  detail::SessionDeviceHooks device_hooks(rig_, &watch, &stop);
  devices::Expected<ContinuousResult> run =
      devices::make_error(devices::DeviceErrorKind::kInterrupted, "", "");
  try {
    run = run_continuous(config_, rig_, psi, continuous_options(config_), &stop, resume, hooks);
  } catch (const SurfaceRegistrationFailed& e) {
    // The registration retracted the tip; the scan cannot go on, nor be resumed as it is.
    log(EventLevel::kError, "registration", e.what());
    repository_.set_status(scan_id_, storage::ScanStatus::kFailed);
    result.end = ScanEnd::kNoSurface;
    result.failure = e.what();
    result.physical_duration_s = elapsed_s(rig_.clock) - t0;
    return result;
  }
  raise_hold_log_failure();
  result.total_samples = static_cast<int>(readings);
  result.physical_duration_s = elapsed_s(rig_.clock) - t0;
  if (!run) {
    if (run.error().kind == devices::DeviceErrorKind::kInterrupted && stop.load()) {
      // A device wait the stop ended: in the registration (run again on resume unless it was
      // stored), or on the way to a line.
      log(EventLevel::kWarning, "stop",
          registered
              ? "stopped by the operator; the line in progress is slid again on resume"
              : fmt::format("stopped by the operator during the registration; {} of {} lattice contacts "
                            "are stored and a resume searches only the rest",
                            contacts_stored, lattice_points));
      end_with(ScanEnd::kInterrupted, nullptr);
    } else {
      end_with(ScanEnd::kDeviceFailure, &run.error());
    }
    return result;
  }
  result.registration_s = run->registration_s;
  if (run->aborted) {
    log(EventLevel::kError, "safety",
        fmt::format("force above {} g while sliding: scan aborted", config_.probe.safety_force_limit_g));
    end_with(ScanEnd::kSafetyAbort, nullptr);
  } else if (run->stopped) {
    if (!stop.load() && watch.too_long().load()) {
      log(EventLevel::kWarning, "hold",
          fmt::format("held for {:.1f} s, longer than scan.max_hold_s = {:g} s: the scan stops here",
                      watch.last_hold_s(), watch.max_hold_s()));
    } else {
      log(EventLevel::kWarning, "stop",
          "stopped by the operator; the line in progress is slid again on resume");
    }
    end_with(ScanEnd::kInterrupted, nullptr);
  } else {
    repository_.set_status(scan_id_, storage::ScanStatus::kComplete);
    log(EventLevel::kInfo, "complete",
        fmt::format("{} lines, {} readings, {:.1f} s", progress.done, readings, run->duration_s));
    result.end = ScanEnd::kComplete;
  }
  return result;
}

}  // namespace palp::scan

#include "palp/mapping/scan/session/scan_session.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <utility>

#include <fmt/format.h>

#include "palp/core/notation.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"
#include "palp/mapping/scan/probe/hold_watch.hpp"
#include "palp/storage/storage_error.hpp"
#include "session_device_hooks.hpp"

namespace palp::scan {
namespace {

using rig::detail::elapsed_s;

}  // namespace

const char* to_string(ScanEnd end) {
  switch (end) {
    case ScanEnd::kComplete: return "complete";
    case ScanEnd::kInterrupted: return "interrupted";
    case ScanEnd::kDeviceFailure: return "device failure";
    case ScanEnd::kSafetyAbort: return "safety abort";
    case ScanEnd::kNoSurface: return "no surface";
  }
  return "unknown";
}

std::pair<double, double> grid_point_mm(const RegionConfig& region, int ix, int iy) {
  return {region.origin_mm[0] + ix * region.step_mm, region.origin_mm[1] + iy * region.step_mm};
}

ScanSession::ScanSession(const ScanConfig& config, rig::Rig rig, storage::Repository& repository,
                         std::int64_t scan_id)
    : SessionCore(config, rig, repository, scan_id) {}

ScanResult ScanSession::run(ScanStart& start, const std::atomic<bool>& stop,
                            const ProgressCallback& on_progress) {
  return run(*start.sequence, start.psi, stop, on_progress);
}

devices::Status ScanSession::hold_while_paused(const std::atomic<bool>& stop, ProbeCycle& cycle) {
  if (!pause_requested() || stop.load()) return devices::Done{};
  if (auto s = cycle.retract(); !s) return s;
  log(storage::EventLevel::kInfo, "pause", "paused by the operator; the tip is retracted");
  if (rig::detail::wait_while_paused(rig_.clock, *pause_, [&] { return stop.load(); }))
    log(storage::EventLevel::kInfo, "resume", "resumed by the operator");
  return devices::Done{};
}

ScanResult ScanSession::run(ProbeSequence& sequence, const core::Configuration& psi,
                            const std::atomic<bool>& stop, const ProgressCallback& on_progress) {
  using storage::EventLevel;
  ScanResult result;
  const double t0 = elapsed_s(rig_.clock);

  // Resume: every stored sample, in probe order, goes back into the sequence.
  const auto stored = repository_.list_samples(scan_id_);
  for (const auto& s : stored) sequence.observe({s.ix, s.iy}, s.stiffness_n_per_mm);
  std::int64_t order = stored.empty() ? 0 : stored.back().probe_order + 1;
  int done = static_cast<int>(stored.size());
  if (!stored.empty()) log(EventLevel::kInfo, "resume", fmt::format("resuming with {} stored samples", done));
  repository_.set_status(scan_id_, storage::ScanStatus::kRunning);

  const detail::HoldEventLog::Log log_to = [this](storage::EventLevel level, const std::string& kind,
                                                  const std::string& message) { log(level, kind, message); };
  auto fail = [&](ScanEnd end, const devices::DeviceError* error, ProbeCycle* cycle) {
    if (cycle) {
      // Leave the tip out of the sample if the stage still answers.
      if (auto s = cycle->retract(); !s) {
        result.retract_error = s.error();
        log(EventLevel::kWarning, "retract",
            fmt::format("{}: the retract failed; the tip may still be on the sample", s.error().describe()));
      }
    }
    detail::end_run_short(result, end, error, log_to, repository_, scan_id_);
  };

  auto set = rig_.robot.set_configuration(psi);
  if (!set) {
    fail(ScanEnd::kDeviceFailure, &set.error(), nullptr);
    result.total_samples = done;
    return result;
  }
  log(EventLevel::kInfo, "configuration",
      fmt::format("holding theta_L = {:.2f} deg, delta = {:.2f} deg", core::rad_to_deg(psi.theta_L_rad),
                  core::rad_to_deg(psi.delta_rad)));

  bool tared_once = false;
  ScanProgress progress{done, sequence.planned_points(), done, storage::kMissing, 0.0};
  detail::HoldEventLog hold_log(log_to);
  HoldWatch watch(rig_.clock, config_.scan.max_hold_s, [&](bool held, double held_for_s) {
    progress.paused = held;
    progress.physical_elapsed_s = elapsed_s(rig_.clock) - t0;
    hold_log.told(held, held_for_s);
    if (on_progress) on_progress(progress);
  });
  const auto raise_hold_log_failure = [&] { hold_log.raise_pending(); };
  const auto stop_for_hold = [&] {
    log(EventLevel::kWarning, "hold",
        fmt::format("held for {:.1f} s, longer than scan.max_hold_s = {:g} s: the scan stops here",
                    watch.last_hold_s(), watch.max_hold_s()));
  };
  detail::SessionDeviceHooks hooks(rig_, &watch, &stop);
  ProbeCycle cycle(config_, rig_, psi);
  cycle.set_stop_request(&stop);
  cycle.set_hold_stop(&watch.too_long());
  try {
    while (true) {
      raise_hold_log_failure();
      if (auto held = hold_while_paused(stop, cycle); !held) {
        result.retract_error = held.error();  // the retract for the pause is what failed
        fail(ScanEnd::kDeviceFailure, &held.error(), nullptr);
        break;
      }
      if (stop.load()) {
        log(EventLevel::kWarning, "stop", "stopped by the operator");
        fail(ScanEnd::kInterrupted, nullptr, &cycle);
        break;
      }
      if (watch.too_long().load()) {
        stop_for_hold();
        fail(ScanEnd::kInterrupted, nullptr, &cycle);
        break;
      }
      const auto point = sequence.next();
      if (!point) {
        repository_.set_status(scan_id_, storage::ScanStatus::kComplete);
        log(EventLevel::kInfo, "complete", fmt::format("{} sample{}", done, done == 1 ? "" : "s"));
        result.end = ScanEnd::kComplete;
        break;
      }
      bool tare = false;
      switch (config_.tare.policy) {
        case TarePolicy::kEveryPoint: tare = true; break;
        case TarePolicy::kEveryRow: tare = !tared_once || sequence.starts_row(*point); break;
        case TarePolicy::kOnce: tare = !tared_once; break;
        case TarePolicy::kNever: tare = false; break;
      }
      const auto [x_mm, y_mm] = grid_point_mm(config_.region, point->ix, point->iy);
      auto outcome = cycle.probe(point->ix, point->iy, x_mm, y_mm, tare);
      raise_hold_log_failure();
      if (!outcome) {
        fail(ScanEnd::kDeviceFailure, &outcome.error(), &cycle);
        break;
      }
      if (outcome->stopped) {
        if (!stop.load() && watch.too_long().load()) {
          stop_for_hold();
          log(EventLevel::kWarning, "stop", "the point in progress is probed again on resume");
        } else {
          log(EventLevel::kWarning, "stop",
              "stopped by the operator during a probe; the point is probed again on resume");
        }
        fail(ScanEnd::kInterrupted, nullptr, &cycle);
        break;
      }
      if (outcome->remeasured > 0) {
        log(EventLevel::kInfo, "hold",
            fmt::format("point ({}, {}) measured again: a feed hold came during its indentation or readings",
                        point->ix, point->iy));
      }
      if (tare) tared_once = true;
      storage::SampleRecord sample = outcome->sample;
      sample.scan_id = scan_id_;
      sample.probe_order = order++;
      sample.strategy = sequence.strategy_name();
      repository_.insert_sample(sample);  // committed before the next probe starts
      ++done;
      ++result.probed_this_run;
      sequence.observe(*point, sample.stiffness_n_per_mm);
      if (sample.flags != 0) {
        log(EventLevel::kWarning, "flagged",
            fmt::format("point ({}, {}) flags {:#x}", sample.ix, sample.iy, sample.flags));
      }
      progress.done = done;
      progress.paused = watch.held();
      progress.last_stiffness_n_per_mm = sample.stiffness_n_per_mm;
      progress.physical_elapsed_s = elapsed_s(rig_.clock) - t0;
      progress.ix = sample.ix;
      progress.iy = sample.iy;
      progress.x_mm = sample.x_mm;
      progress.y_mm = sample.y_mm;
      progress.normal_force_n = sample.normal_force_n;
      progress.flags = sample.flags;
      if (on_progress) on_progress(progress);
      if (outcome->abort_scan) {
        log(EventLevel::kError, "safety",
            fmt::format("force above {} g at ({}, {}): scan aborted", config_.probe.safety_force_limit_g,
                        sample.ix, sample.iy));
        fail(ScanEnd::kSafetyAbort, nullptr, &cycle);
        break;
      }
    }
  } catch (const storage::StorageError&) {
    // The database failed (busy past its timeout, disk full): the tip leaves the sample
    // before the error reaches the caller, who marks the scan interrupted if it can.
    [[maybe_unused]] auto retracted = cycle.retract();
    throw;
  }
  result.total_samples = done;
  result.physical_duration_s = elapsed_s(rig_.clock) - t0;
  return result;
}

}  // namespace palp::scan

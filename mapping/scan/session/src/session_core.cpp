#include "palp/mapping/scan/session/session_core.hpp"

#include <utility>

#include <fmt/format.h>

#include "line_strategy.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"
#include "palp/mapping/scan/probe/hold_watch.hpp"
#include "palp/mapping/scan/session/session_strategy.hpp"
#include "palp/storage/storage_error.hpp"
#include "point_strategy.hpp"
#include "session_device_hooks.hpp"

namespace palp::scan {

using rig::detail::elapsed_s;
using storage::EventLevel;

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

SessionCore::SessionCore(const ScanConfig& config, rig::Rig rig, storage::Repository& repository,
                         std::int64_t scan_id, std::unique_ptr<SessionStrategy> strategy)
    : config_(config),
      rig_(rig),
      repository_(repository),
      scan_id_(scan_id),
      strategy_(std::move(strategy)) {}

SessionCore::~SessionCore() = default;

void SessionCore::log(storage::EventLevel level, const std::string& kind, const std::string& message) {
  repository_.log_event(scan_id_, level, kind, message);
  if (on_event_) on_event_(level, kind, message);
}

ScanResult SessionCore::run(ScanStart& start, const std::atomic<bool>& stop,
                            const ProgressCallback& on_progress) {
  ScanResult result;
  const double t0 = elapsed_s(rig_.clock);
  SessionStrategy& strategy = *strategy_;

  const detail::HoldEventLog::Log log_to = [this](storage::EventLevel level, const std::string& kind,
                                                  const std::string& message) { log(level, kind, message); };
  ScanProgress progress;
  detail::HoldEventLog hold_log(log_to);
  HoldWatch watch(rig_.clock, config_.scan.max_hold_s, [&](bool held, double held_for_s) {
    progress.paused = held;
    progress.physical_elapsed_s = elapsed_s(rig_.clock) - t0;
    hold_log.told(held, held_for_s);
    if (on_progress) on_progress(progress);
  });
  SessionRun run{.config = config_,
                 .rig = rig_,
                 .repository = repository_,
                 .scan_id = scan_id_,
                 .start = start,
                 .psi = start.psi,
                 .stop = stop,
                 .hold_stop = watch.too_long(),
                 .progress = progress,
                 .log = log_to,
                 .tell_progress = [&] {
                   progress.paused = watch.held();
                   progress.physical_elapsed_s = elapsed_s(rig_.clock) - t0;
                   if (on_progress) on_progress(progress);
                 }};
  const auto report = [&] {
    strategy.report(result);
    result.physical_duration_s = elapsed_s(rig_.clock) - t0;
    return result;
  };

  // Resume: what the scan stored, before it is marked running.
  strategy.resume(run);
  repository_.set_status(scan_id_, storage::ScanStatus::kRunning);

  // Ends the run short: the tip out of the sample first (`retract`) if the stage still answers.
  const auto fail = [&](ScanEnd end, const devices::DeviceError* error, bool retract) {
    if (retract) {
      if (auto s = strategy.retract(run, SessionStrategy::Why::kEnd); !s) {
        result.retract_error = s.error();
        log(EventLevel::kWarning, "retract", s.error().describe() + strategy.retract_failed_message());
      }
    }
    detail::end_run_short(result, end, error, log_to, repository_, scan_id_);
  };
  const auto psi = start.psi;
  if (auto set = rig_.robot.set_configuration(psi); !set) {
    fail(ScanEnd::kDeviceFailure, &set.error(), false);
    return report();
  }
  log(EventLevel::kInfo, "configuration",
      fmt::format("holding theta_L = {:.2f} deg, delta = {:.2f} deg", core::rad_to_deg(psi.theta_L_rad),
                  core::rad_to_deg(psi.delta_rad)));

  // A stop: the operator's, or a feed hold that lasted too long (`in_unit`: it cut a unit short).
  const auto stopped = [&](bool in_unit) {
    if (!stop.load() && watch.too_long().load()) {
      log(EventLevel::kWarning, "hold",
          fmt::format("held for {:.1f} s, longer than scan.max_hold_s = {:g} s: the scan stops here",
                      watch.last_hold_s(), watch.max_hold_s()));
      if (const std::string note = strategy.held_in_unit_note(); in_unit && !note.empty())
        log(EventLevel::kWarning, "stop", note);
    } else {
      log(EventLevel::kWarning, "stop", strategy.stopped_message(in_unit));
    }
    fail(ScanEnd::kInterrupted, nullptr, true);
  };
  // How a step of the strategy ended the run; false: it goes on.
  const auto ended = [&](const devices::Expected<StepEnd>& step) {
    if (!step) {
      // A device wait the stop ended is the stop's.
      if (step.error().kind == devices::DeviceErrorKind::kInterrupted && stop.load()) {
        stopped(true);
      } else {
        fail(ScanEnd::kDeviceFailure, &step.error(), true);
      }
      return true;
    }
    switch (*step) {
      case StepEnd::kDone: return false;
      case StepEnd::kStopped: stopped(true); return true;
      case StepEnd::kSafetyAbort: fail(ScanEnd::kSafetyAbort, nullptr, true); return true;
      case StepEnd::kNoSurface:
        // Nothing to run on; the scan cannot go on, nor be resumed as it is.
        repository_.set_status(scan_id_, storage::ScanStatus::kFailed);
        result.end = ScanEnd::kNoSurface;
        return true;
    }
    return true;
  };

  detail::SessionDeviceHooks hooks(rig_, &watch, &stop);
  try {
    const auto prepared = strategy.prepare(run);
    hold_log.raise_pending();
    if (ended(prepared)) return report();
    while (true) {
      hold_log.raise_pending();
      if (pause_requested() && !stop.load() && !watch.too_long().load()) {
        // The unit in progress is finished; the tip leaves the sample for the hold.
        if (auto s = strategy.retract(run, SessionStrategy::Why::kPause); !s) {
          result.retract_error = s.error();  // the retract for the pause is what failed
          fail(ScanEnd::kDeviceFailure, &s.error(), false);
          break;
        }
        log(EventLevel::kInfo, "pause", strategy.paused_message());
        if (rig::detail::wait_while_paused(rig_.clock, *pause_,
                                           [&] { return stop.load() || watch.too_long().load(); }))
          log(EventLevel::kInfo, "resume", "resumed by the operator");
      }
      if (stop.load() || watch.too_long().load()) {
        stopped(false);
        break;
      }
      if (!strategy.next(run)) {
        if (auto s = strategy.finish(run); !s) {
          ended(devices::Expected<StepEnd>(s.error()));
          break;
        }
        strategy.conclude(run);
        repository_.set_status(scan_id_, storage::ScanStatus::kComplete);
        log(EventLevel::kInfo, "complete", strategy.complete_message());
        result.end = ScanEnd::kComplete;
        break;
      }
      const auto step = strategy.run_unit(run);
      hold_log.raise_pending();
      if (ended(step)) break;
    }
  } catch (const storage::StorageError&) {
    // The database failed (busy past its timeout, disk full): the tip leaves the sample
    // before the error reaches the caller, who marks the scan interrupted if it can.
    [[maybe_unused]] auto retracted = strategy.retract(run, SessionStrategy::Why::kEnd);
    throw;
  }
  return report();
}

std::unique_ptr<SessionCore> make_session(const ScanConfig& config, rig::Rig rig,
                                          storage::Repository& repository, std::int64_t scan_id) {
  std::unique_ptr<SessionStrategy> strategy;
  switch (config.scan.strategy) {
    case Strategy::kContinuous: strategy = std::make_unique<detail::LineStrategy>(); break;
    case Strategy::kRaster:
    case Strategy::kAdaptive: strategy = std::make_unique<detail::PointStrategy>(); break;
  }
  return std::make_unique<SessionCore>(config, rig, repository, scan_id, std::move(strategy));
}

}  // namespace palp::scan

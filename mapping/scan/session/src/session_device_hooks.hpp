#pragma once
// What the scan sessions share around the devices: their hold watch and stop request on the
// rig for as long as a session runs (the stage tells the watch of feed holds, and every device
// wait ends on the stop request), and the events log of those holds.

#include <atomic>
#include <exception>
#include <functional>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "palp/devices/positioner.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::scan::detail {

class SessionDeviceHooks {
 public:
  SessionDeviceHooks(rig::Rig rig, devices::HoldObserver* watch, const std::atomic<bool>* stop) : rig_(rig) {
    rig_.stage.set_hold_observer(watch);
    rig_.stage.set_stop_request(stop);
    rig_.robot.set_stop_request(stop);
  }
  ~SessionDeviceHooks() {
    rig_.stage.set_hold_observer(nullptr);
    rig_.stage.set_stop_request(nullptr);
    rig_.robot.set_stop_request(nullptr);
  }
  SessionDeviceHooks(const SessionDeviceHooks&) = delete;
  SessionDeviceHooks& operator=(const SessionDeviceHooks&) = delete;

 private:
  rig::Rig rig_;
};

// Logs a feed hold as it begins and ends. Told from inside the stage's calls: a database failure
// is kept and raised by raise_pending() once the stage call has returned, so that the driver is
// never left mid-exchange.
class HoldEventLog {
 public:
  using Log = std::function<void(storage::EventLevel, const std::string& kind, const std::string& message)>;
  explicit HoldEventLog(Log log) : log_(std::move(log)) {}

  void told(bool held, double held_for_s) {
    try {
      if (held) {
        log_(storage::EventLevel::kInfo, "hold", "paused (feed hold)");
      } else {
        log_(storage::EventLevel::kInfo, "hold", fmt::format("resumed after a hold of {:.1f} s", held_for_s));
      }
    } catch (const storage::StorageError&) {
      if (!failure_) failure_ = std::current_exception();
    }
  }
  void raise_pending() {
    if (failure_) std::rethrow_exception(std::exchange(failure_, nullptr));
  }

 private:
  Log log_;
  std::exception_ptr failure_;
};

// Ends a run short of complete: the result says how (with the device error, logged), and the
// scan is marked failed after a safety abort, else interrupted (resumable).
inline void end_run_short(ScanResult& result, ScanEnd end, const devices::DeviceError* error,
                          const HoldEventLog::Log& log, storage::Repository& repository,
                          std::int64_t scan_id) {
  result.end = end;
  if (error) {
    result.error = *error;
    log(storage::EventLevel::kError, "device", error->describe());
  }
  repository.set_status(scan_id, end == ScanEnd::kSafetyAbort ? storage::ScanStatus::kFailed
                                                              : storage::ScanStatus::kInterrupted);
}

}  // namespace palp::scan::detail

#pragma once
// The rig and the scan run by the console. One worker thread owns the devices (they are not
// thread-safe): it runs the scan's session (the same SessionCore, rows and events as
// `palpate scan`) and the rig commands, and polls the idle stage for the rig panel. Requests
// never wait on a device, except start and resume, which answer once the scan has started.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "palp/console/config_folder.hpp"
#include "palp/console/live_hub.hpp"
#include "palp/console/rig_allowlist.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/scan_lifecycle.hpp"

namespace palp::console {

// A request the controller refuses: the HTTP status to answer with, and for a bad config
// its dotted key.
class ControlError : public std::runtime_error {
 public:
  ControlError(int http_status, const std::string& message, std::string key = {})
      : std::runtime_error(message), http_status_(http_status), key_(std::move(key)) {}
  int http_status() const { return http_status_; }
  const std::string& key() const { return key_; }

 private:
  int http_status_;
  std::string key_;
};

// What a jog did. `jog`: {"end": "done|force limit|stopped", "watched", "feed_mm_per_min",
// "position_mm", "tip_force_n" (sensed standing still at the end), "peak_force_n",
// "force_limit_g"}.
struct JogResult {
  bool force_limited = false;  // stopped, or refused before moving, by probe.jog_force_limit_g
  std::string message;         // when force_limited: what stopped it, where, and how to go on
  nlohmann::json jog = nlohmann::json::object();
};

class ScanController {
 public:
  // `rig_config_path` (--config) and `configs` (--configs) name the devices a scan started
  // here may open besides the simulator (rig_allowlist.hpp).
  ScanController(std::string db_path, std::string software_version, LiveHub& hub,
                 const std::optional<std::string>& rig_config_path = std::nullopt, ConfigFolder configs = {});
  // Stops a running scan (left interrupted, tip retracted) and joins the worker.
  ~ScanController();
  ScanController(const ScanController&) = delete;
  ScanController& operator=(const ScanController&) = delete;

  // Parses `config_text` with the strict scan-config reader (400 naming the key), refuses a
  // device that is not the operator's rig nor the simulator (403 naming the key, before
  // anything connects), refuses while a scan runs (409), opens the config's devices (502 if they fail), records the scan
  // and starts its session. Returns the new scan's id once it runs.
  std::int64_t start(const std::string& config_text);
  // Resumes the paused running scan `id`, or continues an interrupted one (as `palpate scan
  // --resume`). 404 unknown, 409 complete, running elsewhere, or another scan running; 403
  // for a stored configuration naming a device that is not allowed here (as start).
  std::int64_t resume(std::int64_t id);
  // The running scan `id` (409 if it is not the one running here).
  void pause(std::int64_t id);
  void stop(std::int64_t id);

  // Rig commands (409 while a scan runs or with no rig open; 502 for a device failure).
  // A jog watches the sensed tip force and stops at probe.jog_force_limit_g of the rig's
  // configuration (guarded_jog.hpp; a retract, -Z only, is never stopped by it), pushing each
  // force as a live "rig" message. Where the robot's configuration cannot sense the force
  // along the contact normal (the straight robot), a jog at or above region.safe_z_mm first
  // takes the scan's probing configuration, and one below it is refused (409). Starting at
  // or above region.safe_z_mm (clear of the sample) it takes a tare baseline, kept for
  // later jogs at the same configuration.
  JogResult jog_mm(double dx_mm, double dy_mm, double dz_mm, double feed_mm_per_min);
  void home();
  void unlock();
  // Always accepted, never waits: the stage driver resets the controller from inside the call
  // it is in (a scan's move, a jog), so the stage stops dead within a poll period; a running
  // scan ends interrupted (its retract refused: the position is lost), and the rig reports
  // "position lost" until homed. An idle stage is stopped by the worker.
  void emergency_stop();

  // {"state": "idle|running|paused|stopping|no rig|alarm|position lost|disconnected", "scan_id",
  //  "position_mm": [x, y, z], "configuration_deg": {...}, "devices": {...},
  //  "tip_force_n": last sensed normal force, "error": last device error}
  nlohmann::json rig_status() const;
  std::optional<std::int64_t> running_scan() const;

 private:
  ScanController(std::string db_path, std::string software_version, LiveHub& hub,
                 std::optional<scan::ScanConfig> rig_config, ConfigFolder configs);
  // Runs `job` on the worker and waits for it (its exceptions come back here).
  void on_worker(std::function<void()> job);
  void post(std::function<void()> job);
  void worker_loop();
  void poll_idle_rig();
  void open_rig_for(const scan::ScanConfig& config, bool resume);
  std::int64_t launch(scan::ScanLifecycle lifecycle);
  void require_idle_rig(const char* what) const;
  JogResult jog_on_worker(const core::Vector3& d_S_m, double feed_mm_per_min);

  std::string db_path_;
  std::string version_;
  LiveHub& hub_;
  RigAllowlist allowlist_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool quit_ = false;

  // Owned by the worker thread.
  std::optional<scan::ScanConfig> rig_config_;
  std::optional<rig::OpenedRig> rig_;
  // The jogs' baseline tau, out of contact, and the configuration it was taken at.
  struct JogTare {
    core::Configuration psi;
    core::Vector3 tau_N;
  };
  std::optional<JogTare> jog_tare_;

  // Shared state (mutex_).
  std::optional<std::int64_t> running_;
  bool launching_ = false;  // a start or resume is opening its devices
  nlohmann::json status_ = nlohmann::json::object();
  std::atomic<bool> stop_{false};
  std::atomic<bool> pause_{false};
  std::atomic<bool> emergency_{false};  // the stage driver's emergency request
  std::atomic<bool> quitting_{false};   // the controller is going away: a jog halts
  bool position_lost_ = false;          // since an emergency stop, until homed
  std::thread worker_;
};

}  // namespace palp::console

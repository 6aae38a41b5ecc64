#include "palp/console/scan_controller.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "palp/mapping/scan/plan/calibration_choice.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/session/guarded_jog.hpp"
#include "palp/mapping/scan/session/scan_lifecycle.hpp"
#include "palp/mapping/scan/session/scan_run.hpp"
#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using SteadyClock = std::chrono::steady_clock;

constexpr auto kIdlePollPeriod = std::chrono::seconds(1);

std::string rig_state_of(const devices::DeviceError& e) {
  switch (e.kind) {
    case devices::DeviceErrorKind::kAlarm: return "alarm";
    case devices::DeviceErrorKind::kPositionLost: return "position lost";
    case devices::DeviceErrorKind::kDisconnected:
    case devices::DeviceErrorKind::kConnectFailed:
    case devices::DeviceErrorKind::kTimeout: return "disconnected";
    case devices::DeviceErrorKind::kInUse: return "in use";
    default: return "error";
  }
}

scan::ScanConfig parse_config(const std::string& text, const std::string& source) {
  try {
    return scan::parse_scan_config(text, source);
  } catch (const core::ConfigError& e) {
    throw ControlError(400, e.what(), e.key());
  } catch (const std::invalid_argument& e) {
    throw ControlError(400, e.what());
  }
}

json devices_json(const scan::DevicesConfig& d) {
  return {{"stage", d.stage}, {"actuators", d.actuators}, {"loadcells", d.loadcells}};
}

std::optional<scan::ScanConfig> load_rig_config(const std::optional<std::string>& path) {
  if (!path) return std::nullopt;
  return scan::load_scan_config(*path);  // ConfigError
}

}  // namespace

ScanController::ScanController(std::string db_path, std::string software_version, LiveHub& hub,
                               const std::optional<std::string>& rig_config_path, ConfigFolder configs)
    : ScanController(std::move(db_path), std::move(software_version), hub, load_rig_config(rig_config_path),
                     std::move(configs)) {}

ScanController::ScanController(std::string db_path, std::string software_version, LiveHub& hub,
                               std::optional<scan::ScanConfig> rig_config, ConfigFolder configs)
    : db_path_(std::move(db_path)),
      version_(std::move(software_version)),
      hub_(hub),
      allowlist_(rig_config, std::move(configs)) {
  status_ = {{"state", "no rig"}};
  worker_ = std::thread([this] { worker_loop(); });
  if (rig_config) {
    post([this, config = *rig_config] {
      try {
        open_rig_for(config, false);
      } catch (const ControlError& e) {
        std::lock_guard lock(mutex_);
        status_["error"] = e.what();
      }
    });
  }
}

ScanController::~ScanController() {
  quitting_.store(true);
  stop_.store(true);
  pause_.store(false);
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  worker_.join();
}

void ScanController::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_all();
}

void ScanController::on_worker(std::function<void()> job) {
  auto task = std::make_shared<std::packaged_task<void()>>(std::move(job));
  auto done = task->get_future();
  post([task] { (*task)(); });
  done.get();
}

void ScanController::worker_loop() {
  while (true) {
    std::function<void()> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, kIdlePollPeriod, [this] { return quit_ || !jobs_.empty(); });
      if (quit_) break;
      if (!jobs_.empty()) {
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
    }
    if (job) {
      job();
    } else {
      poll_idle_rig();
    }
  }
  // Jobs still queued (a start racing the shutdown) are abandoned: their futures report it.
  std::lock_guard lock(mutex_);
  jobs_.clear();
}

void ScanController::poll_idle_rig() {
  if (!rig_) return;
  json update;
  auto p = rig_->stage->position_m();
  if (p) {
    std::lock_guard lock(mutex_);
    update["state"] = position_lost_ ? "position lost" : "idle";
    update["position_mm"] = {core::m_to_mm((*p)[0]), core::m_to_mm((*p)[1]), core::m_to_mm((*p)[2])};
    update["error"] = nullptr;
  } else {
    update["state"] = rig_state_of(p.error());
    update["error"] = p.error().describe();
  }
  if (auto psi = rig_->robot->configuration()) {
    update["configuration_deg"] = {{"theta_L", core::rad_to_deg(psi->theta_L_rad)},
                                   {"delta", core::rad_to_deg(psi->delta_rad)}};
  }
  std::lock_guard lock(mutex_);
  if (running_) return;
  for (auto it = update.begin(); it != update.end(); ++it) status_[it.key()] = it.value();
}

void ScanController::open_rig_for(const scan::ScanConfig& config, bool resume) {
  rig_.reset();  // a serial port is opened by one owner at a time
  rig_config_.reset();
  jog_tare_.reset();
  auto opened = rig::open_rig(config, nullptr, scan::stage_open_options(resume));
  if (!opened) {
    std::lock_guard lock(mutex_);
    status_ = {{"state", rig_state_of(opened.error())},
               {"error", opened.error().describe()},
               {"devices", devices_json(config.devices)}};
    // Another process drives the rig: a conflict the operator resolves, not a broken device.
    const bool in_use = opened.error().kind == devices::DeviceErrorKind::kInUse;
    throw ControlError(in_use ? 409 : 502, opened.error().describe());
  }
  rig_.emplace(std::move(*opened));
  rig_->stage->set_emergency_request(&emergency_);
  rig_config_ = config;
  std::lock_guard lock(mutex_);
  position_lost_ = false;  // a new connection: the controller says what it knows
  status_ = {
      {"state", "idle"}, {"devices", devices_json(config.devices)}, {"simulated", config.devices.simulated}};
}

std::optional<std::int64_t> ScanController::running_scan() const {
  std::lock_guard lock(mutex_);
  return running_;
}

json ScanController::rig_status() const {
  std::lock_guard lock(mutex_);
  json j = status_;
  j["scan_id"] = running_ ? json(*running_) : json(nullptr);
  if (running_) {
    j["state"] = emergency_.load() ? "position lost"
                 : stop_.load()    ? "stopping"
                 : pause_.load()   ? "paused"
                                   : "running";
  }
  return j;
}

std::int64_t ScanController::start(const std::string& config_text) {
  scan::ScanConfig config = parse_config(config_text, "POST /api/scans");
  allowlist_.check(config.devices);
  // The calibration records it chooses ([calibration]), looked up by reading only.
  try {
    scan::apply_calibrations_from_file(config, db_path_);
  } catch (const core::ConfigError& e) {
    throw ControlError(400, e.what(), e.key());
  }
  return launch(scan::ScanLifecycle(std::move(config), db_path_, version_));  // ConfigError: 400 (Api)
}

std::int64_t ScanController::resume(std::int64_t id) {
  {
    std::lock_guard lock(mutex_);
    if (running_ && *running_ == id) {
      pause_.store(false);
      return id;
    }
  }
  std::optional<scan::ScanToResume> stored;
  try {
    stored.emplace(scan::find_scan_to_resume(db_path_, id));
  } catch (const storage::StorageError& e) {
    if (e.kind() != storage::StorageError::Kind::kNotFound) throw;
    throw ControlError(404, fmt::format("no scan {}", id));
  } catch (const scan::ScanRefused& e) {
    if (e.reason() == scan::ScanRefused::Reason::kNoScan)
      throw ControlError(404, fmt::format("no scan {}", id));
    throw ControlError(409, e.what());
  } catch (const core::ConfigError& e) {
    throw ControlError(400, e.what(), e.key());
  }
  allowlist_.check(stored->config.devices);
  return launch(scan::ScanLifecycle(std::move(*stored), {}, db_path_, version_));
}

std::int64_t ScanController::launch(scan::ScanLifecycle lifecycle) {
  {
    std::lock_guard lock(mutex_);
    if (running_) throw ControlError(409, fmt::format("scan {} is running", *running_));
    // A second start while the first opens its devices is refused too, never queued.
    if (launching_) throw ControlError(409, "another scan is starting");
    launching_ = true;
  }
  auto started = std::make_shared<std::promise<std::int64_t>>();
  auto started_future = started->get_future();
  post([this, life = std::make_shared<scan::ScanLifecycle>(std::move(lifecycle)), started]() mutable {
    std::int64_t id = 0;
    try {
      const auto open =
          [this](const scan::ScanConfig& config,
                 const devices::factory::PositionerOpenOptions& stage) -> devices::Expected<rig::Rig> {
        open_rig_for(config, stage.home_if_locked);  // ControlError 409 (in use) or 502
        return rig_->rig();
      };
      auto begun = life->begin(open);
      if (!begun) throw ControlError(502, begun.error().describe());
      id = *begun;
      stop_.store(false);
      pause_.store(false);
      std::lock_guard lock(mutex_);
      running_ = id;
      launching_ = false;
    } catch (const scan::ScanRefused& e) {
      {
        std::lock_guard lock(mutex_);
        launching_ = false;
      }
      started->set_exception(std::make_exception_ptr(ControlError(409, e.what())));
      return;
    } catch (...) {
      {
        std::lock_guard lock(mutex_);
        launching_ = false;
      }
      started->set_exception(std::current_exception());
      return;
    }
    started->set_value(id);
    hub_.state(id, "running");
    {
      std::lock_guard lock(mutex_);
      status_["configuration_deg"] = {{"theta_L", core::rad_to_deg(life->start().psi.theta_L_rad)},
                                      {"delta", core::rad_to_deg(life->start().psi.delta_rad)}};
    }

    const auto on_event = [this, id](storage::EventLevel level, const std::string& kind,
                                     const std::string& message) {
      hub_.event(id, storage::utc_now_iso8601(), storage::to_string(level), kind, message);
      if (level == storage::EventLevel::kError) hub_.alarm(id, kind, message);
      if (kind == "pause") hub_.state(id, "paused");
      if (kind == "resume") hub_.state(id, "running");
    };
    const auto wall_start = SteadyClock::now();
    auto last_map = wall_start;
    bool map_announced = false;
    int first_done = -1;
    const auto on_progress = [&](const scan::ScanProgress& p) {
      const auto now = SteadyClock::now();
      if (first_done < 0) first_done = p.done_at_start;
      const double wall_s = std::chrono::duration<double>(now - wall_start).count();
      const double rate = wall_s > 0.0 ? (p.done - first_done) / wall_s : 0.0;
      // A continuous scan tells of whole lines (counts_lines), not of one probed point.
      if (!p.counts_lines) {
        hub_.sample(id, {{"ix", p.ix},
                         {"iy", p.iy},
                         {"x_mm", p.x_mm},
                         {"y_mm", p.y_mm},
                         {"stiffness_n_per_mm", scan::number_or_null(p.last_stiffness_n_per_mm)},
                         {"normal_force_n", scan::number_or_null(p.normal_force_n)},
                         {"flags", p.flags}});
      }
      json progress = {{"done", p.done},
                       {"planned", p.planned},
                       {"unit", p.counts_lines ? "lines" : "points"},
                       {"physical_elapsed_s", p.physical_elapsed_s},
                       {"wall_elapsed_s", wall_s},
                       {"points_per_s", rate},
                       {"eta_s", rate > 0.0 ? json((p.planned - p.done) / rate) : json(nullptr)}};
      if (p.counts_lines) progress["readings"] = p.readings;
      hub_.progress(id, progress);
      std::lock_guard lock(mutex_);
      if (!p.counts_lines) {
        status_["position_mm"] = {p.x_mm, p.y_mm, nullptr};
        status_["tip_force_n"] = scan::number_or_null(p.normal_force_n);
      }
      // The first map once a few points (or a line) are in, then one every few seconds.
      const int enough = p.counts_lines ? 1 : 4;
      if ((!map_announced && p.done >= enough) || now - last_map > std::chrono::seconds(3)) {
        map_announced = true;
        last_map = now;
        hub_.map_ready(id, p.done);
      }
    };
    const scan::ScanOutcome outcome = life->run(
        {.stop = &stop_,
         .pause = &pause_,
         .on_progress = on_progress,
         .on_event = on_event,
         // The session has retracted the tip; the scan is marked interrupted next if the
         // database lets it, else the released run lock makes it show so.
         .on_storage_failure = [&](const storage::StorageError& e) { hub_.alarm(id, "storage", e.what()); }});
    const scan::ScanResult& result = outcome.result;
    if (emergency_.load()) {
      // The driver reset the stage inside the call the session was in, or the session ended
      // between stage calls: either way the stage is stopped now, and the scan's events say so.
      const auto stopped = rig_->stage->emergency_stop();
      const std::string message =
          stopped ? "emergency stop: the stage controller was reset; its position is lost until homed"
                  : "emergency stop: " + stopped.error().describe();
      try {
        life->repository().log_event(id, storage::EventLevel::kError, "estop", message);
      } catch (const storage::StorageError& e) {
        hub_.alarm(id, "storage", e.what());
      }
      hub_.event(id, storage::utc_now_iso8601(), "error", "estop", message);
      hub_.alarm(id, "estop", message);
    }
    if (result.end == scan::ScanEnd::kComplete && !outcome.storage_failure) {
      scan::MapRequest request;
      request.default_directory = std::filesystem::absolute(db_path_).parent_path();
      try {
        life->make_map(request);
      } catch (const std::exception& e) {
        // The scan itself is stored and complete; only its map is missing (palpate map ID).
        try {
          life->repository().log_event(id, storage::EventLevel::kWarning, "map", e.what());
        } catch (const storage::StorageError& s) {
          hub_.alarm(id, "storage", s.what());
        }
        hub_.event(id, storage::utc_now_iso8601(), "warning", "map", e.what());
      }
    }
    const std::string final_state = life->stored_status();
    hub_.map_ready(id, result.total_samples);
    {
      std::lock_guard lock(mutex_);
      running_.reset();
    }
    pause_.store(false);
    hub_.state(id, final_state);
    life.reset();  // the run lock released before the next scan can start here
  });
  if (started_future.wait_for(std::chrono::minutes(2)) != std::future_status::ready)
    throw ControlError(504, "the devices did not come up within 2 minutes");
  return started_future.get();
}

void ScanController::pause(std::int64_t id) {
  std::lock_guard lock(mutex_);
  if (!running_ || *running_ != id) throw ControlError(409, fmt::format("scan {} is not running here", id));
  pause_.store(true);
}

void ScanController::stop(std::int64_t id) {
  std::lock_guard lock(mutex_);
  if (!running_ || *running_ != id) throw ControlError(409, fmt::format("scan {} is not running here", id));
  stop_.store(true);
  pause_.store(false);
}

void ScanController::require_idle_rig(const char* what) const {
  std::lock_guard lock(mutex_);
  if (running_) throw ControlError(409, fmt::format("{}: scan {} is running", what, *running_));
}

JogResult ScanController::jog_mm(double dx_mm, double dy_mm, double dz_mm, double feed_mm_per_min) {
  require_idle_rig("jog");
  for (const double d : {dx_mm, dy_mm, dz_mm, feed_mm_per_min}) {
    if (!std::isfinite(d)) throw ControlError(400, "jog: every distance and the feed must be finite numbers");
  }
  if (std::abs(dx_mm) > 50 || std::abs(dy_mm) > 50 || std::abs(dz_mm) > 10)
    throw ControlError(400, "jog: at most 50 mm in x and y and 10 mm in z at a time");
  if (feed_mm_per_min <= 0) throw ControlError(400, "jog: feed_mm_per_min must be positive");
  JogResult result;
  on_worker([&] {
    result = jog_on_worker(core::Vector3(core::mm_to_m(dx_mm), core::mm_to_m(dy_mm), core::mm_to_m(dz_mm)),
                           feed_mm_per_min);
  });
  return result;
}

JogResult ScanController::jog_on_worker(const core::Vector3& d_S_m, double feed_mm_per_min) {
  if (!rig_ || !rig_config_) throw ControlError(409, "jog: no rig is open");
  {
    std::lock_guard lock(mutex_);
    if (position_lost_)
      throw ControlError(502, "jog: the stage's position is lost since the emergency stop; home it first");
  }
  const scan::ScanConfig& config = *rig_config_;
  const auto device_failure = [](const devices::DeviceError& e) {
    return ControlError(502, "jog: " + e.describe());
  };
  auto psi = rig_->robot->configuration();
  if (!psi) throw device_failure(psi.error());
  auto at = rig_->stage->position_m();
  if (!at) throw device_failure(at.error());
  const double z_mm = core::m_to_mm((*at)(2));
  const bool clear_of_sample = z_mm <= config.region.safe_z_mm;
  const bool retracts = scan::GuardedJog::retracts(d_S_m);

  if (!retracts && !scan::jog_force_sensible_at(config, *psi)) {
    if (!clear_of_sample) {
      throw ControlError(
          409,
          fmt::format("jog: at the robot's configuration (theta_L {:.1f} deg, delta {:.1f} deg) the tip "
                      "force along the contact normal cannot be sensed; retract (-z) to region.safe_z_mm "
                      "({:g} mm) or above, where a jog takes the probing configuration first",
                      core::rad_to_deg(psi->theta_L_rad), core::rad_to_deg(psi->delta_rad),
                      config.region.safe_z_mm));
    }
    // As a scan does before it probes; the stage is clear of the sample here.
    const core::Configuration probing = scan::choose_probing_configuration(config);
    if (auto s = rig_->robot->set_configuration(probing); !s) throw device_failure(s.error());
    psi = probing;
  }
  const auto same_psi = [](const core::Configuration& a, const core::Configuration& b) {
    constexpr double kTolerance_rad = 1e-4;
    return std::abs(a.theta_L_rad - b.theta_L_rad) < kTolerance_rad &&
           std::abs(a.delta_rad - b.delta_rad) < kTolerance_rad;
  };
  if (jog_tare_ && !same_psi(jog_tare_->psi, *psi)) jog_tare_.reset();
  // Clear of the sample the baseline is taken afresh (the cells drift); below, the last one
  // at this configuration serves, or none (the model's).
  if (!retracts && clear_of_sample) {
    auto baseline = rig_->robot->read_tau(config.tare.readings);
    if (!baseline) throw device_failure(baseline.error());
    jog_tare_ = JogTare{*psi, baseline->tau_N};
  }

  {
    std::lock_guard lock(mutex_);
    status_["state"] = "jogging";
    status_["configuration_deg"] = {{"theta_L", core::rad_to_deg(psi->theta_L_rad)},
                                    {"delta", core::rad_to_deg(psi->delta_rad)}};
  }
  scan::GuardedJog jog(config, rig_->rig(), *psi,
                       jog_tare_ ? std::optional<core::Vector3>(jog_tare_->tau_N) : std::nullopt);
  jog.set_stop_request(&quitting_);
  const auto position_json = [](const core::Vector3& p_S_m) {
    return json::array({core::m_to_mm(p_S_m(0)), core::m_to_mm(p_S_m(1)), core::m_to_mm(p_S_m(2))});
  };
  auto outcome = jog.jog_by(d_S_m, feed_mm_per_min, [&](const scan::JogReading& r) {
    hub_.rig_reading({{"time_s", r.time_s},
                      {"tip_force_n", r.force_N},
                      {"position_mm", position_json(r.p_SO_S)},
                      {"moving", r.moving}});
    std::lock_guard lock(mutex_);
    status_["tip_force_n"] = r.force_N;
    status_["position_mm"] = position_json(r.p_SO_S);
  });
  if (!outcome) {
    poll_idle_rig();
    throw device_failure(outcome.error());
  }
  poll_idle_rig();

  JogResult result;
  const char* end = outcome->end == scan::JogEnd::kForceLimit ? "force limit"
                    : outcome->end == scan::JogEnd::kStopped  ? "stopped"
                                                              : "done";
  const core::Vector3 p_mm = core::m_to_mm(outcome->p_SO_S);
  result.jog = {{"end", end},
                {"watched", outcome->watched},
                {"feed_mm_per_min", outcome->feed_mm_per_min},
                {"position_mm", position_json(outcome->p_SO_S)},
                {"tip_force_n", outcome->force_N},
                {"peak_force_n", outcome->peak_force_N},
                {"force_limit_g", config.probe.jog_force_limit_g}};
  if (outcome->end == scan::JogEnd::kForceLimit) {
    result.force_limited = true;
    result.message = fmt::format(
        "jog stopped by the force limit: sensed {:.1f} g, over probe.jog_force_limit_g = {:g} g, at stage "
        "({:.3f}, {:.3f}, {:.3f}) mm{}; retract (-z) to move on",
        core::newtons_to_grams(std::max(outcome->peak_force_N, outcome->force_N)),
        config.probe.jog_force_limit_g, p_mm(0), p_mm(1), p_mm(2),
        outcome->feed_mm_per_min > 0.0 ? "" : " (it did not move)");
  }
  return result;
}

void ScanController::home() {
  require_idle_rig("home");
  on_worker([&] {
    if (!rig_) throw ControlError(409, "home: no rig is open");
    if (auto s = rig_->stage->home(); !s) throw ControlError(502, s.error().describe());
    {
      std::lock_guard lock(mutex_);
      position_lost_ = false;
    }
    poll_idle_rig();
  });
}

void ScanController::unlock() {
  require_idle_rig("unlock");
  on_worker([&] {
    if (!rig_) throw ControlError(409, "unlock: no rig is open");
    if (auto s = rig_->stage->unlock(); !s) throw ControlError(502, s.error().describe());
    poll_idle_rig();
  });
}

void ScanController::emergency_stop() {
  // The driver sees the request from inside its wait and resets the controller itself: the
  // devices are written by the worker thread only.
  emergency_.store(true);
  stop_.store(true);
  pause_.store(false);
  {
    std::lock_guard lock(mutex_);
    position_lost_ = true;
    status_["state"] = "position lost";
  }
  // Behind the scan's job: once the session has ended, or at once when idle, the stage is
  // stopped (again: a reset of a stage already stopped changes nothing) and the request lowered.
  post([this] {
    if (rig_) {
      if (auto s = rig_->stage->emergency_stop(); !s) {
        std::lock_guard lock(mutex_);
        status_["error"] = s.error().describe();
      }
    }
    emergency_.store(false);
    poll_idle_rig();
  });
}

}  // namespace palp::console

#pragma once
// The simulated world: one clock, the XYZ stage carrying the phantom, the robot whose
// actuation unit is a second three-axis machine, and the load cells. Thread-safe: the
// simulated servers (GRBL emulators, load-cell stream) call it from their own threads;
// every method locks one mutex (never held while waiting on the clock).
//
// Who uses what:
//   GRBL emulator   queue_move / queue_dwell / feed_hold / resume / jog_cancel / home /
//                   unlock / soft_reset / status / motion_end_time / finish_motion /
//                   take_alarm, for Unit::kStage and Unit::kActuators (mm, mm/min).
//   load-cell server load_cell_period, load_cell_sample(k) (one line per sample index k
//                   once clock().now() >= k * period), or read_load_cells() (now).
//   fault injection inject_load_cell_fault / clear_load_cell_faults / schedule_alarm.
//   pulley          set_tip_load / tip_load (weights hung on the tip, PulleyEmulator).
//   tests, scan acceptance  ground truth: contact(), tau_true_n(), psi(), tip_in_stage_mm(),
//                   stage_xy_over_sample_mm(), inclusion_stage_xy_mm(), phantom().
//
// Physics at time t: q(t) from the actuators -> psi (core::configuration_from_joints) ->
// tip T (core::tip_pose) -> into the stage frame by X_SB -> into the sample frame K by the
// stage position(t), phantom.origin_mm and the sample's yaw on the carriage (R_SK = Rz(yaw),
// about K's origin) -> sphere/phantom contact (Hertz + Dimitriadis + Coulomb friction with
// the relative velocity) -> F_T_B = R_BS R_SK F_K,
// W_T_B = [F_T_B + F_load_T_B; 0] (F_load_T_B: weights hung on the tip through a pulley)
// -> tau = core::actuation_forces(psi, W_T_B) (Eq. (15)) -> load cells.
// Everything is a function of (t, commands, seed): the same query at the same time gives
// the same answer.

#include <array>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include <Eigen/Core>

#include "palp/core/types.hpp"
#include "palp/devices/sim/clock.hpp"
#include "palp/devices/sim/load_cell_model.hpp"
#include "palp/devices/sim/phantom.hpp"
#include "palp/devices/sim/robot_model.hpp"
#include "palp/devices/sim/stage_model.hpp"
#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

enum class Unit { kStage, kActuators };
const char* to_string(Unit unit);  // "stage", "actuators"

struct LoadCellReading {
  std::int64_t sample_index = 0;
  Duration time{0};
  Counts counts{};
};

// Ground truth of the contact at one instant.
struct ContactTruth {
  Duration time{0};
  core::Configuration psi;
  Eigen::Vector3d q_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d stage_mm = Eigen::Vector3d::Zero();    // stage MPos
  Eigen::Vector3d p_ST_S_mm = Eigen::Vector3d::Zero();   // tip in the stage frame
  Eigen::Vector3d p_KT_K_mm = Eigen::Vector3d::Zero();   // tip in the sample frame
  PhantomContact contact;                                // in K (S turned by the yaw)
  Eigen::Vector3d F_T_B = Eigen::Vector3d::Zero();       // contact force on the tip, base frame, N
  Eigen::Vector3d F_load_T_B = Eigen::Vector3d::Zero();  // the pulley's pure force on the tip, N
  Eigen::Vector3d normal_B = Eigen::Vector3d::UnitZ();   // surface normal in B
  Eigen::Vector3d tau_n = Eigen::Vector3d::Zero();       // Eq. (15), no pretension/noise
};

class World {
 public:
  // Validates the config (ConfigError). `clock`: share an existing one; null creates a
  // SimClock from config.clock.
  explicit World(WorldConfig config, std::shared_ptr<SimClock> clock = nullptr);

  const WorldConfig& config() const { return config_; }
  const std::shared_ptr<SimClock>& clock() const { return clock_; }
  Duration now() const { return clock_->now(); }  // simulated elapsed time

  // --- the two GRBL machines (mm, mm/min), at clock().now() -----------------------------
  MoveResult queue_move(Unit unit, const Eigen::Vector3d& target_mm, double feed_mm_per_min, MoveKind kind);
  void queue_dwell(Unit unit, Duration dwell);
  void feed_hold(Unit unit);
  void resume(Unit unit);
  // Feed / rapid override in percent (StageModel::set_overrides), and their values.
  void set_overrides(Unit unit, int feed_percent, int rapid_percent);
  std::pair<int, int> overrides(Unit unit) const;
  void jog_cancel(Unit unit);
  MoveResult home(Unit unit);
  void unlock(Unit unit);
  void soft_reset(Unit unit);
  StageStatus status(Unit unit) const;
  // When the queued motion ends (see StageModel::motion_end_time); Duration::max() if held.
  Duration motion_end_time(Unit unit) const;
  // Let the queued motion finish: instant clock -> advance it to motion_end_time; other
  // modes -> wait for simulated time to get there (at most `wall_timeout`). Returns true
  // if the motion ended (false while held or on timeout).
  bool finish_motion(Unit unit, std::chrono::steady_clock::duration wall_timeout = std::chrono::seconds(60));
  // An alarm raised by the model (soft limit, injected, reset while moving) that has not
  // been reported yet: returned once, so the emulator pushes exactly one ALARM:N.
  std::optional<int> take_alarm(Unit unit);

  // --- load cells -----------------------------------------------------------------------
  Duration load_cell_period() const;
  LoadCellReading read_load_cells();  // sample index of now, physics as load_cell_sample
  // Sample k: physics at max(k * period - latency, time of the last command), noise of index k.
  LoadCellReading load_cell_sample(std::int64_t k);

  // --- weights hung on the tip through a pulley -----------------------------------------
  // A pure force at the tip point T, in the base frame (N), from now on, in addition to any
  // contact force: the load cells see it through Eq. (15) like any other tip wrench.
  // Throws std::invalid_argument for a non-finite force.
  void set_tip_load(const Eigen::Vector3d& F_load_T_B);
  Eigen::Vector3d tip_load() const;

  // A known mass hung on backbone `channel` (0..2) for the load-cell calibration: the cell
  // sees its weight (grams-force) on top of the robot's actuation force; 0 takes it off.
  // Throws std::out_of_range for another channel, std::invalid_argument for a mass that is
  // negative or not finite.
  void hang_mass(int channel, double mass_g);
  std::array<double, 3> hung_masses_g() const;

  // --- faults ---------------------------------------------------------------------------
  void inject_load_cell_fault(int channel, LoadCellFault fault);  // channel 0..2
  void clear_load_cell_faults();
  void schedule_alarm(Unit unit, const AlarmFault& fault);
  void raise_alarm(Unit unit, int code, bool position_lost);  // at once

  // --- ground truth ---------------------------------------------------------------------
  ContactTruth contact() const;  // now
  // At a time between the last command and now (the models keep no earlier history; throws
  // std::invalid_argument outside that span).
  ContactTruth contact_at(Duration t) const;
  core::Configuration psi() const;
  Eigen::Vector3d tau_true_n() const;       // Eq. (15) at now, no pretension/noise
  Eigen::Vector3d tip_in_stage_mm() const;  // p_ST_S at now (depends on q only)
  // Stage MPos x, y at which the tip is above the sample point (x_K, y_K), for the current q:
  // MPos_xy = p_ST_xy - origin_xy - (R_SK p_K)_xy.
  Eigen::Vector2d stage_xy_over_sample_mm(const Eigen::Vector2d& p_K_mm) const;
  // Its inverse: the sample point (K, mm) under the tip with the stage at MPos x, y.
  Eigen::Vector2d sample_xy_under_tip_mm(const Eigen::Vector2d& stage_xy_mm) const;
  std::vector<Eigen::Vector2d> inclusion_stage_xy_mm() const;  // each ball's centre
  // Stage Z at which the tip sphere just touches the surface at stage (x, y), current q.
  double contact_stage_z_mm(const Eigen::Vector2d& stage_xy_mm) const;
  const Phantom& phantom() const { return phantom_; }
  const RobotModel& robot() const { return robot_; }
  const LoadCellModel& load_cells() const { return load_cells_; }

 private:
  StageModel& unit(Unit u) { return u == Unit::kStage ? stage_ : actuators_; }
  const StageModel& unit(Unit u) const { return u == Unit::kStage ? stage_ : actuators_; }
  ContactTruth contact_locked(Duration t) const;
  // When the physics a load-cell reading due at sample_time shows happened.
  Duration shown_time_locked(Duration sample_time) const;
  Duration note_command();  // now, remembered as the time of the last command

  WorldConfig config_;
  std::shared_ptr<SimClock> clock_;
  mutable std::mutex mutex_;
  StageModel stage_;
  StageModel actuators_;
  Phantom phantom_;
  RobotModel robot_;
  LoadCellModel load_cells_;
  Eigen::Matrix3d R_SK_ = Eigen::Matrix3d::Identity();  // the sample's yaw on the carriage
  // tau_n plus the weight of the hung masses: what the cells are loaded with.
  Eigen::Vector3d cell_load_n(const ContactTruth& c) const;

  Duration last_command_{0};
  Eigen::Vector3d F_load_T_B_ = Eigen::Vector3d::Zero();
  std::array<double, 3> hung_mass_g_{0.0, 0.0, 0.0};
  std::array<unsigned, 2> alarm_reported_{0, 0};  // serial of the last alarm returned by take_alarm
};

}  // namespace palp::devices::sim

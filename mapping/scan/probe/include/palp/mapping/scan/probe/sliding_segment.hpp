#pragma once
// One segment of sliding palpation: the tip is in contact at the start (the caller has
// brought the stage there at the probe depth), the stage moves in a straight line to the end
// while the load cells stream, and every reading becomes a contact force at a position.
//
//   1. start the move (Positioner::start_move_to) and stream the load cells
//      (LoadCells::next_reading, each stamped with the time its force acted: arrival minus the
//      board's latency);
//   2. between readings, ask the stage's status every report_period (GRBL '?', at most 10 Hz)
//      until it reports standing still at the end;
//   3. place each reading on the stage's path by its time (StageTrack), and sense its force with
//      the point-contact-with-friction prior, Eq. (21): the force lies in the plane of the
//      contact normal n_n and the sliding direction n_t, no moment. n_t is the stage's direction
//      of motion in the tangent plane: the tip slides over the sample opposite to the stage, and
//      the friction on the tip opposes that, so friction_N = F . n_t is positive whichever way
//      the row runs, and friction_N / normal_N estimates mu.
//
// Safety: every reading's force is checked as it arrives; above the limit the stage is halted
// at once (Positioner::halt: feed hold, the rest of the move dropped, position kept) and the
// segment ends with over_limit. A stop request halts it the same way (stopped). A deadline
// that never fires while the stage reports progress: kTimeout when its reports stay unchanged
// for stall_timeout while it should be moving.

#include <atomic>
#include <chrono>
#include <optional>
#include <vector>

#include "palp/core/force_sensor.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"

namespace palp::scan {

struct SlidingOptions {
  std::chrono::nanoseconds report_period = std::chrono::milliseconds(100);
  std::chrono::nanoseconds stall_timeout = std::chrono::seconds(2);
  double safety_force_limit_N = 5.0;
  std::optional<rig::StageLimits> stage;  // times the status polls (streamed_move.hpp)
};

struct SlidingReading {
  std::chrono::nanoseconds time{0};              // when its force acted (rig clock)
  core::Vector3 p_SO_S = core::Vector3::Zero();  // stage position then, m
  core::Vector3 v_S = core::Vector3::Zero();     // stage velocity then, m/s
  core::Vector3 tau_N = core::Vector3::Zero();   // actuation forces (calibrated)
  core::Vector3 F_T_B = core::Vector3::Zero();   // sensed force on the tip
  double normal_N = 0.0;                         // F . n_n
  double friction_N = 0.0;                       // F . n_t
  double residual = 0.0;                         // SensedWrench::residual
  // The prior's axes it was sensed with, Eq. (21): contact normal and sliding direction in B.
  core::Vector3 n_n_B = core::Vector3::UnitZ();
  core::Vector3 n_t_B = core::Vector3::UnitX();
  // The stage last reported a feed hold before its force acted: the tip stood still, so the
  // friction is static, not the sliding friction Eq. (21) expects along n_t.
  bool held = false;
};

struct SlidingOutcome {
  std::vector<SlidingReading> readings;  // those that acted while the stage moved, in time order
  std::vector<devices::StageReport> reports;
  bool over_limit = false;  // halted by the force limit
  bool stopped = false;     // halted by the stop request
  double peak_force_N = 0.0;
};

class SlidingSegment {
 public:
  // `R_BS`: the stage frame in the robot's base frame; `psi` the configuration held while
  // sliding; `tare_tau_N` the baseline tau out of contact at psi (as for discrete probes).
  SlidingSegment(rig::Rig rig, const core::RobotParameters& params, const core::Configuration& psi,
                 const core::Matrix3& R_BS, std::optional<core::Vector3> tare_tau_N, SlidingOptions options);

  // Slides from where the stage is to `to_S_m` at `feed_mm_per_min`; `normal_S` is the unit
  // outward surface normal (the tissue's force on the tip) in S. Throws std::invalid_argument
  // for a zero-length segment, a normal that is not unit or parallel to the motion, or a
  // feed that is not positive; device failures come back as the error (the stage halted
  // first where it still answers).
  devices::Expected<SlidingOutcome> slide(const core::Vector3& to_S_m, double feed_mm_per_min,
                                          const core::Vector3& normal_S);

  // The baseline the next slide() senses with (a new one taken out of contact).
  void set_tare(const core::Vector3& tare_tau_N) { tare_tau_N_ = tare_tau_N; }
  // Senses `reading` again from its tau with `tare_tau_N` as the baseline, with the prior it was
  // read with: its force, normal, friction and residual change, nothing else.
  void resense(SlidingReading& reading, const core::Vector3& tare_tau_N) const;

  void set_stop_request(const std::atomic<bool>* stop) { stop_ = stop; }
  // A second flag that halts it as the stop request does (a feed hold that lasted too long).
  void set_hold_stop(const std::atomic<bool>* hold_stop) { hold_stop_ = hold_stop; }

 private:
  [[nodiscard]] bool stop_requested() const {
    return (stop_ && stop_->load()) || (hold_stop_ && hold_stop_->load());
  }

  rig::Rig rig_;
  core::IntrinsicForceSensor sensor_;
  core::Configuration psi_;
  core::Matrix3 R_BS_;
  std::optional<core::Vector3> tare_tau_N_;
  SlidingOptions options_;
  const std::atomic<bool>* stop_ = nullptr;
  const std::atomic<bool>* hold_stop_ = nullptr;
};

}  // namespace palp::scan

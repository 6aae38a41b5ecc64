#pragma once
// A jog of the stage by hand (the console's rig panel), watching the tip force as the probe's
// contact search does (probe_cycle.hpp): the operator drives the stage towards a sample the
// console knows nothing of, so the sensed force is the only guard.
//
// - A move whose only component is -Z retracts (stage convention, scan_config.hpp: +Z presses
//   the sample into the tip, -Z takes it away): it is never stopped by the force, so a stage
//   stopped at the limit can always be backed off.
// - Any other move is watched. It is refused before it starts when the force already exceeds
//   the limit; while it runs the load cells stream, each reading's force is sensed at the
//   configuration the robot holds (frictionless point-contact prior along the contact normal,
//   with the tare baseline given, else the model), and once the mean of the last
//   kJogForceWindow readings exceeds the limit the stage is halted (feed hold, the rest of the
//   move dropped, position kept).
// - A watched move towards the sample (+Z), or one that starts in contact (a force at or above
//   probe.contact_threshold_g), runs at most at probe.approach_feed_mm_per_min, the contact
//   search's feed: what the stage travels between the force passing the limit and standing
//   still (the cells' latency, the mean, the status round trip, the deceleration) stays a
//   fraction of a millimetre.

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>

#include "palp/core/force_sensor.hpp"
#include "palp/core/types.hpp"
#include "palp/core/wrench_prior.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {

// Readings in the mean the limit is checked against (as the contact search's step reads).
inline constexpr int kJogForceWindow = 4;

// One force of a jog, as it is sensed.
struct JogReading {
  double time_s = 0.0;                           // rig clock, when the force acted
  double force_N = 0.0;                          // |F| sensed, mean of the last readings
  core::Vector3 p_SO_S = core::Vector3::Zero();  // stage position last reported, m
  bool moving = false;                           // the stage was moving then
};

enum class JogEnd {
  kDone,        // the whole move ran
  kForceLimit,  // halted (or refused before moving) by the force limit
  kStopped,     // halted by the stop request
};

struct JogOutcome {
  JogEnd end = JogEnd::kDone;
  bool watched = true;                           // false: a retract, never stopped by the force
  core::Vector3 p_SO_S = core::Vector3::Zero();  // where the stage stands at the end, m
  double force_N = 0.0;                          // sensed there, standing still
  double peak_force_N = 0.0;                     // highest mean while it moved
  double feed_mm_per_min = 0.0;                  // the feed it ran at (0: it did not move)
};

// Whether the force along the contact normal can be sensed at `psi` about as well as at the
// configuration a scan of `config` probes at (not at the straight robot, where sensing has
// rank 1 and a push along its axis shows only as a common tension).
bool jog_force_sensible_at(const ScanConfig& config, const core::Configuration& psi);

class GuardedJog {
 public:
  using Listener = std::function<void(const JogReading&)>;

  // `psi`: the configuration the robot holds now; `tare_tau_N`: a baseline tau out of contact
  // at psi, if one is known. The limit is config.probe.jog_force_limit_g.
  GuardedJog(const ScanConfig& config, rig::Rig rig, const core::Configuration& psi,
             std::optional<core::Vector3> tare_tau_N);

  // A -Z-only move (never stopped by the force).
  static bool retracts(const core::Vector3& d_S_m);

  // Moves the stage by `d_S_m` at most at `feed_mm_per_min` (header comment), telling
  // `listener` every force sensed. Device failures come back as the error, the stage halted
  // first where it still answers; a target outside the travel is the stage's kLimit.
  devices::Expected<JogOutcome> jog_by(const core::Vector3& d_S_m, double feed_mm_per_min,
                                       const Listener& listener);

  // Set: the move in progress is halted and ends kStopped. Must outlive the jog.
  void set_stop_request(const std::atomic<bool>* stop) { stop_ = stop; }

 private:
  devices::Expected<double> standing_force_N();
  double force_N(const core::Vector3& tau_N) const;
  bool stop_requested() const { return stop_ != nullptr && stop_->load(); }

  const ScanConfig& config_;
  rig::Rig rig_;
  core::Configuration psi_;
  std::optional<core::Vector3> tare_tau_N_;
  core::IntrinsicForceSensor sensor_;
  core::WrenchPrior prior_;
  const std::atomic<bool>* stop_ = nullptr;
};

}  // namespace palp::scan

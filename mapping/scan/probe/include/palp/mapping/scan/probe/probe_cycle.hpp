#pragma once
// One probe of one grid point: lateral move at clearance, tare out of contact when asked, the
// force-indentation curve, the contact point and modulus fitted to it, retraction.
//
// The curve (probe.method = "curve", the default) is one stroke at probe.curve_feed while the
// load cells stream, each reading placed on the stage's track at the time its force acted
// (streamed_move.hpp) and sensed with the frictionless point-contact prior along the known
// normal: vertical and along the configured normal, or, on a slope the fitted contacts around
// the point show (contact_slope.hpp), along their plane's normal. It runs from
// probe.curve_lead_mm above the expected contact to depth_mm past it (and
// a little more, kStrokeOvershootMm): the expected contact is the last fitted one (the
// neighbour's), so that most points need no search at all. When there is none, or the stroke
// missed the contact (too little baseline before it, or the depth not reached), the threshold
// search below finds it first and the stroke runs again around it: the threshold is only the
// trigger. core/contact_fit.hpp then fits the contact point, the baseline and Young's
// modulus; normal_force_n is the force at exactly depth_mm past the fitted contact, read off
// the curve, and stiffness that over depth_mm. A curve without contact is flagged no_contact, a
// curve cut short by the safety limit safety_limit (or saturated), a curve too noisy to fit
// too_noisy: each keeps its curve and gets no number.
//
// probe.method = "threshold" is the definition of scans stored before curves:
// contact is the stage Z where the sensed normal force crosses the contact threshold,
// interpolated linearly between the last search step below it and the first above, and
// the probe depth is measured from there. On soft tissue the crossing lies a
// little past the untouched surface (Hertz: 3 g needs ~0.27 mm of a 1.5 mm tip in 90 kPa
// silicone), so keep the threshold just above the sensing noise. The crossing is where the
// force rises fastest, so it is located far more precisely than an extrapolated zero-force
// point (a Hertz fit F^(2/3) ~ z to the few low-force search readings scatters the depth,
// and so the stiffness, about five times more). Every point uses the
// same definition, so stiffness values compare.
//
// In the threshold method, the probe indents by depth_mm from that crossing, settles and
// averages probe.readings.
//
// A feed hold reported between the start of the indentation and the end of the readings
// (the stage asked once more after them, since a stage standing still shows a hold only
// when asked) makes the probe start over at its lateral position once the hold is
// released: a sample whose indentation or settling was interrupted is never stored.
//
// Stage convention (scan_config.hpp): +Z presses the sample into the tip; "up" in this
// file means towards the tip (+Z), retracting is -Z.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "palp/core/force_sensor.hpp"
#include "palp/core/types.hpp"
#include "palp/core/wrench_prior.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/robot.hpp"
#include "palp/mapping/rig/rig.hpp"
#include "palp/mapping/scan/probe/contact_slope.hpp"
#include "palp/mapping/scan/probe/stroke_feed.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"

namespace palp::scan {

// The curve's stroke ends this far past depth_mm below the expected contact: room for the
// read-off window around depth_mm (kReadOffHalfWindowMm), for a contact up to 0.2 mm deeper
// than expected (a neighbour 1 mm away on a 5 degree slope is 0.09 mm off), and readings
// where the force rises fastest, which place the contact best (on 90 kPa at 60 mm/min going
// 0.3 mm rather than 0.15 mm past the depth takes the contact's scatter from 0.022 to 0.018 mm).
inline constexpr double kStrokeOvershootMm = 0.3;
// After a threshold search the contact lies above the crossing by the force's pre-indent: 3 g
// needs 0.55 mm of a 1.5 mm tip in 30 kPa silicone, the softest phantom the tests hold. The
// stroke starts this far (and curve_lead_mm) above the crossing.
inline constexpr double kThresholdPreIndentMm = 0.6;

// What one probe measured. Flags use storage::sample_flags.
struct ProbeOutcome {
  storage::SampleRecord sample;                    // everything but scan_id, probe_order, strategy
  std::vector<storage::CurveReadingRecord> curve;  // the curve method's force-indentation curve
  bool abort_scan = false;                         // safety limit hit with on_safety_limit = "abort"
  bool stopped = false;  // the stop request came mid-probe: nothing measured, tip retracted
  int remeasured = 0;    // times the probe started over after a feed hold (header comment)
};

// The stage and robot a probe cycle drives, and the clock that times it. Capabilities
// only: any controller family behind them probes the same way.
class ProbeCycle {
 public:
  // `psi` is the configuration the robot holds while probing (already set).
  ProbeCycle(const ScanConfig& config, rig::Rig rig, const core::Configuration& psi);

  // Probes grid point (ix, iy) at stage (x_mm, y_mm). `tare` asks for a fresh baseline
  // tau out of contact before the search. Device failures come back as the error; the
  // stage is retracted first where it still answers.
  devices::Expected<ProbeOutcome> probe(int ix, int iy, double x_mm, double y_mm, bool tare);

  // The stage Z of contact at stage (x_mm, y_mm), without indenting: the same lateral move
  // at clearance, tare and contact search as probe() (the threshold crossing), then the
  // retraction. Empty: no contact
  // within probe.search_range_mm. A prediction of the contact (e.g. extrapolated from the
  // neighbours of a coarse lattice, where a tilted surface changes more between points than
  // the clearance) lowers the lateral move to clearance_mm below it when that is lower, and
  // starts the search just below it. The stop request ends it retracted with
  // DeviceErrorKind::kInterrupted; a sensed force over probe.safety_force_limit_g during the
  // search ends it retracted with kLimit, a saturated load cell with kSaturated.
  devices::Expected<std::optional<double>> find_contact(double x_mm, double y_mm, bool tare,
                                                        std::optional<double> predicted_contact_z_mm = {});

  // The contact at stage (x_mm, y_mm) fitted to a force-indentation curve, for a coarse lattice
  // (the surface registration with probe.method = "curve"): probe()'s own curve and fit, the
  // stroke first around the prediction (else the last fitted contact) and, when that misses,
  // around the threshold crossing of a search started below it. The prediction lowers the
  // lateral move as find_contact's does. `contact_z_mm` is empty when the curve was refused
  // (flags: no_contact, too_noisy); a hold during a stroke strokes again. The stop request, the
  // force limit and a saturated cell end it retracted with the errors find_contact gives. Throws
  // std::logic_error when probe.method is not "curve". `prediction_margin_mm`: how far the
  // contact may lie from the prediction (a plane extrapolated from nearby contacts): the stroke
  // starts and ends that much further out, and the lateral move goes that much higher.
  struct FittedContact {
    std::optional<double> contact_z_mm;  // stage Z of the fitted contact
    double contact_sigma_mm = 0.0;       // its standard uncertainty (the fit's)
    std::uint32_t flags = 0;             // storage::sample_flags of a refused curve
  };
  devices::Expected<FittedContact> fitted_contact(double stage_x_mm, double stage_y_mm, bool tare,
                                                  std::optional<double> predicted_contact_z_mm = {},
                                                  double prediction_margin_mm = 0.0);

  // Every loop of a probe (the search steps, the settling) checks `stop` and ends the probe
  // early, retracted, with ProbeOutcome::stopped when it is set. Must outlive the cycle.
  void set_stop_request(const std::atomic<bool>* stop) { stop_ = stop; }
  // A second flag that stops the probe the same way (a feed hold that lasted too long).
  void set_hold_stop(const std::atomic<bool>* stop) { hold_stop_ = stop; }

  // A contact fitted before this cycle (by the run a resume goes on from), at stage (x_mm, y_mm)
  // and stage Z z_mm: it shows the surface's slope to the probes around it (contact_slope.hpp).
  void remember_contact(double stage_x_mm, double stage_y_mm, double contact_z_mm) {
    slope_.add(stage_x_mm, stage_y_mm, contact_z_mm);
  }

  // Moves the stage to the clearance height (retract), e.g. after an interruption.
  devices::Status retract();

  const std::optional<core::Vector3>& tare_tau_N() const { return tare_tau_N_; }

 private:
  struct ForceReading {
    core::Vector3 tau_N = core::Vector3::Zero();
    core::Vector3 F_T_B = core::Vector3::Zero();  // sensed force on the tip
    double normal_N = 0.0;                        // along the contact normal
    double residual = 0.0;
    bool saturated = false;
  };
  enum class SearchResult { kContact, kNoContact, kSafety, kSaturated, kStopped };
  bool stop_requested() const { return (stop_ && stop_->load()) || (hold_stop_ && hold_stop_->load()); }
  // One attempt; `held` is set when a hold came during the indentation or the readings
  // (then nothing was measured and the tip is retracted).
  devices::Expected<ProbeOutcome> probe_once(int ix, int iy, double x_mm, double y_mm, bool tare, bool* held);
  // The probe from the lateral move on, at a stage position, the contact expected at the
  // prediction when there is one (else at the last fitted contact).
  // `follow_slope`: stroke along the local normal where the contacts around show one (a grid
  // point's probe); a registration's contact strokes vertically (contact_slope.hpp).
  devices::Expected<ProbeOutcome> probe_at_stage(ProbeOutcome out, const Array2& stage_xy, bool tare,
                                                 std::optional<double> predicted_contact_z_mm, bool* held,
                                                 bool follow_slope, double prediction_margin_mm = 0.0);
  // `attempt(&held)` again after each hold, timed from the first (probe()'s remeasurement).
  template <typename Attempt>
  devices::Expected<ProbeOutcome> until_not_held(const Attempt& attempt);
  // The outcome of a probe ended by a stop request, retracted.
  devices::Expected<ProbeOutcome> stopped_outcome();
  // A move that did not complete leaves the stage somewhere on its way.
  devices::Status moved(devices::Status s);
  devices::Status retract_once();
  // Sleeps on the rig clock in short slices so that a stop request ends the wait; false if stopped.
  bool settle(double seconds);

  // The sensed wrench of tau (an averaged reading, or one streamed tau), and the reading it makes.
  core::SensedWrench sense_wrench(const core::Vector3& tau_N) const;
  ForceReading reading(const core::Vector3& tau_N, const core::SensedWrench& w) const;
  devices::Expected<ForceReading> read_force(int readings);
  // The curve method from where approach() left the stage (lateral move and tare done): the
  // stroke from `from_z_mm` to `to_z_mm`, the fit, the sample's numbers. `conclusive` is false
  // when the stroke missed the contact (the caller searches and strokes again). A stroke
  // `widened` past its usual end by a prediction's margin is fitted to its usual part.
  devices::Expected<ProbeOutcome> measure_curve(ProbeOutcome out, double from_z_mm, double to_z_mm,
                                                bool* conclusive, bool* held, bool widened = false);
  // The threshold method's indentation, settling and readings from the crossing.
  devices::Expected<ProbeOutcome> measure_at_threshold(ProbeOutcome out, double contact_z_mm, bool* held);
  // The lateral move at clearance and the tare (what every probe starts with).
  devices::Status arrive(double stage_x_mm, double stage_y_mm, bool tare,
                         std::optional<double> predicted_contact_z_mm, double prediction_margin_mm = 0.0);
  // Retracts, stamps the end and returns `out` with `flag` set.
  devices::Expected<ProbeOutcome> finish(ProbeOutcome out, std::uint32_t flag);
  devices::Status move_z(double z_mm, double feed_mm_per_min);
  devices::Status move_to_mm(const core::Vector3& target_mm, double feed_mm_per_min);
  devices::Status move_xy_at(double x_mm, double y_mm, double z_mm);
  // Steps of `step_mm` from `start_z_mm` until the sensed normal force crosses the threshold.
  devices::Expected<SearchResult> search_contact(double start_z_mm, double step_mm, double* contact_z_mm,
                                                 ForceReading* at_contact);
  // How a search with nothing to expect goes from region.safe_z_mm: in probe.approach_step_mm
  // (find_contact: no indentation past one search step), or in steps of probe.depth_mm (a probe,
  // which indents that deep anyway) to the crossing, then finely again from just above it (the
  // threshold method's contact is the crossing) or not (the curve's stroke finds the contact).
  enum class BlindSearch { kFine, kCoarseThenFine, kCoarse };
  // The lateral move at clearance to stage (x, y), the tare when asked (or when the policy
  // wants a first one) and the contact search: what probe() and find_contact() share.
  devices::Expected<SearchResult> approach(double stage_x_mm, double stage_y_mm, bool tare,
                                           std::optional<double> predicted_contact_z_mm, double* contact_z_mm,
                                           ForceReading* at_contact, BlindSearch blind);
  bool over_safety_limit(const ForceReading& r) const;
  double clearance_z_mm() const;
  // The stroke's direction and prior at stage (x_mm, y_mm): along the local normal the fitted
  // contacts around it give (contact_slope.hpp); else vertical, sensed along the configured normal.
  void aim_prior(double stage_x_mm, double stage_y_mm, bool follow_slope);
  // Whether a stroke along n_S at stage (x, y) stays inside the stage's travel (it moves
  // laterally by its length times the slope); if not, it strokes vertically.
  bool stroke_stays_in_travel(double stage_x_mm, double stage_y_mm, const core::Vector3& n_S) const;

  const ScanConfig& config_;
  rig::Rig rig_;
  core::Configuration psi_;
  core::IntrinsicForceSensor sensor_;
  core::IndentedSample indented_;
  core::WrenchPrior prior_;
  core::Vector3 normal_B_;
  ContactSlope slope_;                                      // the fitted contacts so far, stage frame
  core::Vector3 stroke_normal_S_ = core::Vector3::UnitZ();  // the stroke's direction (aim_prior)
  double travel_feed_mm_per_min_;
  StrokeFeed stroke_feed_;  // the curve's stroke feed, slowed to probe.curve_contact_sigma_mm
  core::Vector3 position_mm_ = core::Vector3::Zero();  // last commanded stage position
  bool position_known_ = false;
  std::optional<double> last_contact_z_mm_;
  std::optional<core::Vector3> tare_tau_N_;
  const std::atomic<bool>* stop_ = nullptr;
  const std::atomic<bool>* hold_stop_ = nullptr;
  bool position_stale_ = false;  // a move ended early (abandoned in a hold): ask the stage
};

}  // namespace palp::scan

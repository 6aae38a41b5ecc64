#include "palp/mapping/scan/session/guarded_jog.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

#include <fmt/format.h>

#include "palp/core/notation.hpp"
#include "palp/core/screw_analysis.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"

namespace palp::scan {
namespace {

using devices::DeviceErrorKind;
using devices::Expected;
using devices::StageReport;
using rig::detail::seconds;

// How often the stage is asked where it is while the cells stream (GRBL '?', at most 10 Hz).
constexpr auto kReportPeriod = std::chrono::milliseconds(100);
// A moving stage whose reports stay unchanged this long has stalled.
constexpr auto kStallTimeout = std::chrono::seconds(2);
// The move's own duration at its feed, times this, plus kDeadlineSlack, bounds the wait.
constexpr double kDeadlineFactor = 2.0;
constexpr auto kDeadlineSlack = std::chrono::seconds(10);
// Sensing this much worse than at the scan's probing configuration counts as not sensing.
constexpr double kMaxNoiseGainRatio = 20.0;

}  // namespace

bool jog_force_sensible_at(const ScanConfig& config, const core::Configuration& psi) {
  const core::Vector3 u_B = config.geometry.contact_normal_B.normalized();
  const double here = core::force_noise_gain(config.robot.parameters, psi, u_B);
  const double probing =
      core::force_noise_gain(config.robot.parameters, choose_probing_configuration(config), u_B);
  return std::isfinite(here) && here <= kMaxNoiseGainRatio * probing;
}

GuardedJog::GuardedJog(const ScanConfig& config, rig::Rig rig, const core::Configuration& psi,
                       std::optional<core::Vector3> tare_tau_N)
    : config_(config),
      rig_(rig),
      psi_(psi),
      tare_tau_N_(std::move(tare_tau_N)),
      sensor_(config.robot.parameters),
      prior_(core::WrenchPrior::frictionless_normal(config.geometry.contact_normal_B)) {}

bool GuardedJog::retracts(const core::Vector3& d_S_m) {
  return d_S_m(0) == 0.0 && d_S_m(1) == 0.0 && d_S_m(2) < 0.0;
}

double GuardedJog::force_N(const core::Vector3& tau_N) const {
  return sensor_.sense(psi_, tau_N, prior_, tare_tau_N_).force_B().norm();
}

Expected<double> GuardedJog::standing_force_N() {
  auto tau = rig_.robot.read_tau(kJogForceWindow);
  if (!tau) return tau.error();
  return force_N(tau->tau_N);
}

Expected<JogOutcome> GuardedJog::jog_by(const core::Vector3& d_S_m, double feed_mm_per_min,
                                        const Listener& listener) {
  const ProbeConfig& probe = config_.probe;
  const double limit_N = core::grams_to_newtons(probe.jog_force_limit_g);
  JogOutcome out;
  out.watched = !retracts(d_S_m);

  auto start = rig_.stage.report();
  if (!start) return start.error();
  auto before = standing_force_N();
  if (!before) return before.error();
  out.p_SO_S = start->p_SO_S;
  out.force_N = *before;
  out.peak_force_N = *before;
  listener({seconds(rig_.clock.now()), *before, start->p_SO_S, false});
  if (out.watched && *before > limit_N) {
    out.end = JogEnd::kForceLimit;
    return out;
  }
  double feed = feed_mm_per_min;
  if (out.watched && (d_S_m(2) > 0.0 || *before >= core::grams_to_newtons(probe.contact_threshold_g)))
    feed = std::min(feed, probe.approach_feed_mm_per_min);
  out.feed_mm_per_min = feed;

  devices::LoadCells& cells = rig_.robot.load_cells();
  if (auto s = cells.start_stream(); !s) return s.error();
  if (auto s = rig_.stage.start_move_to(start->p_SO_S + d_S_m, feed); !s) return s.error();

  const double duration_s = core::m_to_mm(d_S_m.norm()) / feed * 60.0;
  const auto deadline = rig_.clock.now() +
                        std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::duration<double>(kDeadlineFactor * duration_s)) +
                        kDeadlineSlack;
  std::deque<double> window;
  core::Vector3 p_S = start->p_SO_S;
  core::Vector3 last_reported = start->p_SO_S;
  auto next_report = rig_.clock.now() + kReportPeriod;
  std::chrono::nanoseconds unchanged{0};
  const auto fail = [&](const devices::DeviceError& e) -> Expected<JogOutcome> {
    (void)rig_.stage.halt();  // the first failure is the one to report
    return e;
  };
  while (true) {
    if (stop_requested()) {
      out.end = JogEnd::kStopped;
      if (auto h = rig_.stage.halt(); !h) return h.error();
      break;
    }
    auto r = cells.next_reading();
    if (!r) return fail(r.error());
    window.push_back(force_N(r->tau_n()));
    if (window.size() > static_cast<std::size_t>(kJogForceWindow)) window.pop_front();
    const double mean_N =
        std::accumulate(window.begin(), window.end(), 0.0) / static_cast<double>(window.size());
    out.peak_force_N = std::max(out.peak_force_N, mean_N);
    listener({seconds(r->acted), mean_N, p_S, true});
    if (out.watched && mean_N > limit_N) {
      out.end = JogEnd::kForceLimit;
      if (auto h = rig_.stage.halt(); !h) return h.error();
      break;
    }
    const auto now = rig_.clock.now();
    if (now > deadline) {
      return fail(devices::make_error(
          DeviceErrorKind::kTimeout, "stage",
          fmt::format("the jog did not end within {:.1f} s", seconds(deadline - start->time))));
    }
    if (now < next_report) continue;
    next_report = now + kReportPeriod;
    auto rep = rig_.stage.report();
    if (!rep) return fail(rep.error());
    if (rep->motion == StageReport::Motion::kAlarm)
      return devices::make_error(DeviceErrorKind::kAlarm, "stage", "alarm while jogging");
    p_S = rep->p_SO_S;
    if (rep->motion == StageReport::Motion::kIdle) break;
    if (rep->motion != StageReport::Motion::kHeld && rep->p_SO_S == last_reported) {
      unchanged += kReportPeriod;
      if (unchanged >= kStallTimeout)
        return fail(
            devices::make_error(DeviceErrorKind::kTimeout, "stage",
                                fmt::format("no progress while jogging for {:.1f} s", seconds(unchanged))));
    } else {
      unchanged = std::chrono::nanoseconds::zero();
    }
    last_reported = rep->p_SO_S;
  }
  // Standing still now: where, and the force there (what the operator sees at the stop).
  auto end = rig_.stage.report();
  if (!end) return end.error();
  out.p_SO_S = end->p_SO_S;
  auto after = standing_force_N();
  if (!after) return after.error();
  out.force_N = *after;
  listener({seconds(rig_.clock.now()), *after, end->p_SO_S, false});
  return out;
}

}  // namespace palp::scan

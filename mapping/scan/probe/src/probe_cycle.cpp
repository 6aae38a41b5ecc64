#include "palp/mapping/scan/probe/probe_cycle.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "palp/core/contact_fit.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"
#include "palp/mapping/scan/probe/streamed_move.hpp"

namespace palp::scan {
namespace {

using devices::DeviceErrorKind;
using devices::Expected;
using devices::Status;
namespace flags = storage::sample_flags;

// The search reads fewer load-cell samples per step than the measurement: it only has to
// see the threshold crossing; the indented measurement averages probe.readings.
constexpr int kMaxSearchReadings = 4;
// How far below the predicted contact a search starts, in search steps.
constexpr int kSearchLeadSteps = 3;
// How often the search backs off when it starts already in contact (surface higher than
// predicted, e.g. a tilted sample).
constexpr int kMaxBackoffs = 4;

using rig::detail::elapsed_s;
using rig::detail::seconds;

std::array<double, 3> to_grams(const core::Vector3& tau_N) {
  return {core::newtons_to_grams(tau_N(0)), core::newtons_to_grams(tau_N(1)),
          core::newtons_to_grams(tau_N(2))};
}

double travel_feed(const devices::Positioner& stage) {
  const core::Vector3 rates = stage.max_rate_mm_per_min();
  return std::min(rates(0), rates(1));
}

}  // namespace

ProbeCycle::ProbeCycle(const ScanConfig& config, rig::Rig rig, const core::Configuration& psi)
    : config_(config),
      rig_(rig),
      psi_(psi),
      sensor_(config.robot.parameters),
      indented_(config.indented_sample()),
      prior_(core::WrenchPrior::frictionless_normal(config.geometry.contact_normal_B)),
      normal_B_(config.geometry.contact_normal_B.normalized()),
      travel_feed_mm_per_min_(travel_feed(rig.stage)),
      stroke_feed_(config.probe.curve_feed_mm_per_min, config.probe.curve_min_feed_mm_per_min,
                   config.probe.curve_contact_sigma_mm) {}

void ProbeCycle::aim_prior(double stage_x_mm, double stage_y_mm, bool follow_slope) {
  std::optional<core::Vector3> n_S;
  if (follow_slope) n_S = slope_.normal_S(stage_x_mm, stage_y_mm);
  if (n_S && !stroke_stays_in_travel(stage_x_mm, stage_y_mm, *n_S)) n_S.reset();
  stroke_normal_S_ = n_S.value_or(core::Vector3::UnitZ());
  normal_B_ =
      n_S ? core::Vector3(config_.geometry.R_BS() * *n_S) : config_.geometry.contact_normal_B.normalized();
  prior_ = core::WrenchPrior::frictionless_normal(normal_B_);
}

double ProbeCycle::clearance_z_mm() const {
  if (last_contact_z_mm_) return *last_contact_z_mm_ - config_.probe.clearance_mm;
  return config_.region.safe_z_mm;
}

Expected<ProbeCycle::ForceReading> ProbeCycle::read_force(int readings) {
  auto tau = rig_.robot.read_tau(readings);
  if (!tau) {
    if (tau.error().kind == DeviceErrorKind::kSaturated) {
      ForceReading r;
      r.saturated = true;
      return r;
    }
    return tau.error();
  }
  return reading(tau->tau_N, sense_wrench(tau->tau_N));
}

core::SensedWrench ProbeCycle::sense_wrench(const core::Vector3& tau_N) const {
  // Eq. (16)-(20) with the frictionless point-contact prior along the known normal; the
  // baseline tau measured out of contact at the same psi (tare) replaces grad E.
  return sensor_.sense(psi_, tau_N, prior_, tare_tau_N_);
}

ProbeCycle::ForceReading ProbeCycle::reading(const core::Vector3& tau_N, const core::SensedWrench& w) const {
  ForceReading r;
  r.tau_N = tau_N;
  r.F_T_B = w.force_B();
  r.normal_N = normal_B_.dot(r.F_T_B);
  r.residual = w.residual;
  return r;
}

bool ProbeCycle::over_safety_limit(const ForceReading& r) const {
  return core::newtons_to_grams(r.F_T_B.norm()) > config_.probe.safety_force_limit_g;
}

Status ProbeCycle::moved(Status s) {
  if (!s && s.error().kind == DeviceErrorKind::kInterrupted) position_stale_ = true;
  return s;
}

Status ProbeCycle::move_z(double z_mm, double feed_mm_per_min) {
  return move_to_mm({position_mm_(0), position_mm_(1), z_mm}, feed_mm_per_min);
}

Status ProbeCycle::move_to_mm(const core::Vector3& target_mm, double feed_mm_per_min) {
  auto s = moved(rig_.stage.move_to(core::mm_to_m(target_mm), feed_mm_per_min));
  if (!s) return s;
  position_mm_ = target_mm;
  return devices::ok();
}

Status ProbeCycle::move_xy_at(double x_mm, double y_mm, double z_mm) {
  if (!position_known_ || position_stale_) {
    auto p = rig_.stage.position_m();
    if (!p) return p.error();
    position_mm_ = core::m_to_mm(*p);
    position_known_ = true;
    position_stale_ = false;
  }
  // Retract first, then travel, so a lateral move never drags the tip through the sample.
  if (position_mm_(2) > z_mm) {
    if (auto s = move_z(z_mm, travel_feed_mm_per_min_); !s) return s;
  }
  const core::Vector3 target(x_mm, y_mm, z_mm);
  auto s = moved(rig_.stage.move_to(core::mm_to_m(target), travel_feed_mm_per_min_));
  if (!s) return s;
  position_mm_ = target;
  return devices::ok();
}

Status ProbeCycle::retract() {
  auto s = retract_once();
  // A retract held by the operator and given up for a stop: the stage stands free now.
  if (!s && s.error().kind == DeviceErrorKind::kInterrupted) s = retract_once();
  return s;
}

Status ProbeCycle::retract_once() {
  if (!position_known_) return devices::ok();
  if (position_stale_) {
    auto p = rig_.stage.position_m();
    if (!p) return p.error();
    position_mm_ = core::m_to_mm(*p);
    position_stale_ = false;
  }
  const double z = clearance_z_mm();
  if (position_mm_(2) <= z) return devices::ok();
  return move_z(z, travel_feed_mm_per_min_);
}

Expected<ProbeCycle::SearchResult> ProbeCycle::search_contact(double start_z_mm, double step_mm,
                                                              double* contact_z_mm,
                                                              ForceReading* at_contact) {
  const ProbeConfig& probe = config_.probe;
  const int search_readings = std::min(probe.readings, kMaxSearchReadings);
  const double threshold_N = core::grams_to_newtons(probe.contact_threshold_g);
  const double z_max = core::m_to_mm(rig_.stage.travel_m().second(2));

  double start = start_z_mm;
  for (int backoff = 0; backoff <= kMaxBackoffs; ++backoff) {
    if (stop_requested()) return SearchResult::kStopped;
    if (auto s = move_z(start, travel_feed_mm_per_min_); !s) return s.error();
    auto first = read_force(search_readings);
    if (!first) return first.error();
    if (first->saturated) return SearchResult::kSaturated;
    if (over_safety_limit(*first)) return SearchResult::kSafety;
    if (first->normal_N >= threshold_N) {
      // Already in contact: the surface is higher than predicted. Back off and restart.
      start -= probe.clearance_mm;
      continue;
    }
    double z_prev = start;
    double f_prev = first->normal_N;
    const double z_end = std::min(start + probe.search_range_mm, z_max);
    // The range bounds the number of steps, whatever the step: a step too small to change
    // z in floating point ends the search instead of repeating the same position forever.
    const double steps = std::ceil((z_end - start) / step_mm);
    const long long max_steps =
        std::isfinite(steps) ? static_cast<long long>(std::clamp(steps, 0.0, 1e15)) : 0;
    for (long long step = 0; step < max_steps && z_prev + step_mm <= z_end + 1e-9; ++step) {
      if (stop_requested()) return SearchResult::kStopped;
      const double z = z_prev + step_mm;
      if (!(z > z_prev)) break;
      if (auto s = move_z(z, probe.approach_feed_mm_per_min); !s) return s.error();
      auto r = read_force(search_readings);
      if (!r) return r.error();
      if (r->saturated) return SearchResult::kSaturated;
      if (over_safety_limit(*r)) return SearchResult::kSafety;
      if (r->normal_N >= threshold_N) {
        const double fraction =
            std::clamp((threshold_N - f_prev) / std::max(r->normal_N - f_prev, 1e-12), 0.0, 1.0);
        *contact_z_mm = z_prev + fraction * (z - z_prev);
        *at_contact = *r;
        return SearchResult::kContact;
      }
      z_prev = z;
      f_prev = r->normal_N;
    }
    return SearchResult::kNoContact;
  }
  return SearchResult::kNoContact;
}

Status ProbeCycle::arrive(double stage_x_mm, double stage_y_mm, bool tare,
                          std::optional<double> predicted_contact_z_mm, double prediction_margin_mm) {
  const ProbeConfig& probe = config_.probe;
  double travel_z = clearance_z_mm();
  if (predicted_contact_z_mm) {
    const double z_min = core::m_to_mm(rig_.stage.travel_m().first(2));
    travel_z = std::max(
        std::min(travel_z, *predicted_contact_z_mm - probe.clearance_mm - prediction_margin_mm), z_min);
  }
  if (auto st = move_xy_at(stage_x_mm, stage_y_mm, travel_z); !st) return st.error();

  if (tare || (config_.tare.policy != TarePolicy::kNever && !tare_tau_N_)) {
    auto baseline = rig_.robot.read_tau(config_.tare.readings);
    if (!baseline) return baseline.error();
    tare_tau_N_ = baseline->tau_N;
  }
  return devices::ok();
}

Expected<ProbeCycle::SearchResult> ProbeCycle::approach(double stage_x_mm, double stage_y_mm, bool tare,
                                                        std::optional<double> predicted_contact_z_mm,
                                                        double* contact_z_mm, ForceReading* at_contact,
                                                        BlindSearch blind) {
  if (auto st = arrive(stage_x_mm, stage_y_mm, tare, predicted_contact_z_mm); !st) return st.error();
  const double step_mm = config_.probe.approach_step_mm;
  const double lead_mm = kSearchLeadSteps * step_mm;
  const std::optional<double> expected = predicted_contact_z_mm ? predicted_contact_z_mm : last_contact_z_mm_;
  if (expected) return search_contact(*expected - lead_mm, step_mm, contact_z_mm, at_contact);
  // Nothing to expect (a scan's first point, from region.safe_z_mm): steps of probe.depth_mm to
  // the crossing. 8.5 mm down to the paper phantom's surface take 24 s in 0.05 mm steps and 6 s
  // so; a step past the crossing indents no deeper than the probe itself does.
  const double coarse_mm = config_.probe.depth_mm;
  if (blind == BlindSearch::kFine || step_mm >= coarse_mm)
    return search_contact(config_.region.safe_z_mm, step_mm, contact_z_mm, at_contact);
  auto coarse = search_contact(config_.region.safe_z_mm, coarse_mm, contact_z_mm, at_contact);
  if (blind == BlindSearch::kCoarse || !coarse || *coarse != SearchResult::kContact) return coarse;
  // The force rises convexly with depth, so the crossing interpolated between two coarse steps
  // lies above the true one: the fine search starts its lead above it.
  return search_contact(*contact_z_mm - lead_mm, step_mm, contact_z_mm, at_contact);
}

Expected<std::optional<double>> ProbeCycle::find_contact(double x_mm, double y_mm, bool tare,
                                                         std::optional<double> predicted_contact_z_mm) {
  const auto interrupted = [this]() -> Expected<std::optional<double>> {
    if (auto st = retract(); !st) return st.error();
    return devices::make_error(DeviceErrorKind::kInterrupted, "probe", "contact search stopped, retracted");
  };
  double contact_z = 0.0;
  ForceReading at_contact;
  auto found =
      approach(x_mm, y_mm, tare, predicted_contact_z_mm, &contact_z, &at_contact, BlindSearch::kFine);
  if (!found) {
    if (found.error().kind == DeviceErrorKind::kInterrupted && stop_requested()) return interrupted();
    return found.error();
  }
  std::optional<double> result;
  switch (*found) {
    case SearchResult::kStopped: return interrupted();
    case SearchResult::kSafety:
    case SearchResult::kSaturated: {
      if (auto st = retract(); !st) return st.error();
      if (*found == SearchResult::kSaturated) {
        return devices::make_error(
            DeviceErrorKind::kSaturated, "loadcells",
            fmt::format("saturated during the contact search at stage ({:g}, {:g}) mm", x_mm, y_mm));
      }
      return devices::make_error(
          DeviceErrorKind::kLimit, "probe",
          fmt::format("sensed force over probe.safety_force_limit_g = {:g} g during the contact search at "
                      "stage ({:g}, {:g}) mm; retracted",
                      config_.probe.safety_force_limit_g, x_mm, y_mm));
    }
    case SearchResult::kNoContact: break;
    case SearchResult::kContact:
      last_contact_z_mm_ = contact_z;
      result = contact_z;
      break;
  }
  if (auto st = retract(); !st) {
    if (st.error().kind == DeviceErrorKind::kInterrupted && stop_requested()) return interrupted();
    return st.error();
  }
  return result;
}

bool ProbeCycle::settle(double seconds_to_wait) {
  return rig::detail::wait_unless_stopped(rig_.clock, seconds_to_wait, [this] { return stop_requested(); });
}

Expected<ProbeOutcome> ProbeCycle::stopped_outcome() {
  ProbeOutcome out;
  out.stopped = true;
  if (auto st = retract(); !st) return st.error();
  return out;
}

template <typename Attempt>
Expected<ProbeOutcome> ProbeCycle::until_not_held(const Attempt& attempt) {
  const double started_s = elapsed_s(rig_.clock);
  for (int remeasured = 0;; ++remeasured) {
    bool held = false;
    auto out = attempt(&held);
    if (!out) {
      // The devices gave up a wait for the stop (a held move, an average cut short).
      if (out.error().kind == DeviceErrorKind::kInterrupted && stop_requested()) return stopped_outcome();
      return out.error();
    }
    if (out->stopped || !held) {
      out->sample.started_s = started_s;
      out->remeasured = remeasured;
      return out;
    }
    // Each new attempt follows an operator's hold and its release, so this ends with them.
    if (stop_requested()) return stopped_outcome();
  }
}

Expected<ProbeOutcome> ProbeCycle::probe(int ix, int iy, double x_mm, double y_mm, bool tare) {
  return until_not_held([&](bool* held) { return probe_once(ix, iy, x_mm, y_mm, tare, held); });
}

Expected<ProbeCycle::FittedContact> ProbeCycle::fitted_contact(double stage_x_mm, double stage_y_mm,
                                                               bool tare,
                                                               std::optional<double> predicted_contact_z_mm,
                                                               double prediction_margin_mm) {
  if (config_.probe.method != ProbeMethod::kCurve)
    throw std::logic_error("ProbeCycle::fitted_contact: probe.method is not \"curve\"");
  auto out = until_not_held([&](bool* held) {
    ProbeOutcome o;
    o.sample.contact_method = "fit";
    return probe_at_stage(std::move(o), {stage_x_mm, stage_y_mm}, tare, predicted_contact_z_mm, held,
                          /*follow_slope=*/false, prediction_margin_mm);
  });
  if (!out) return out.error();
  if (out->stopped) {
    return devices::make_error(DeviceErrorKind::kInterrupted, "probe", "contact search stopped, retracted");
  }
  const storage::SampleRecord& s = out->sample;
  // As find_contact: a force over the limit or a saturated cell ends the search with an error,
  // whatever probe.on_safety_limit says of a sample.
  if ((s.flags & flags::kSaturated) != 0) {
    return devices::make_error(
        DeviceErrorKind::kSaturated, "loadcells",
        fmt::format("saturated during the contact curve at stage ({:g}, {:g}) mm", stage_x_mm, stage_y_mm));
  }
  if ((s.flags & flags::kSafetyLimit) != 0) {
    return devices::make_error(
        DeviceErrorKind::kLimit, "probe",
        fmt::format("sensed force over probe.safety_force_limit_g = {:g} g during the contact curve at "
                    "stage ({:g}, {:g}) mm; retracted",
                    config_.probe.safety_force_limit_g, stage_x_mm, stage_y_mm));
  }
  FittedContact c;
  c.flags = s.flags;
  if (s.flags == 0 && std::isfinite(s.contact_z_mm)) {
    c.contact_z_mm = s.contact_z_mm;
    c.contact_sigma_mm = s.contact_sigma_mm;
  }
  return c;
}

Expected<ProbeOutcome> ProbeCycle::finish(ProbeOutcome out, std::uint32_t flag) {
  out.sample.flags |= flag;
  if (flag == flags::kSafetyLimit && config_.probe.on_safety_limit == SafetyPolicy::kAbort)
    out.abort_scan = true;
  if (auto st = retract(); !st) return st.error();
  out.sample.finished_s = elapsed_s(rig_.clock);
  return out;
}

Expected<ProbeOutcome> ProbeCycle::probe_once(int ix, int iy, double x_mm, double y_mm, bool tare,
                                              bool* held) {
  const ProbeConfig& probe = config_.probe;
  ProbeOutcome out;
  storage::SampleRecord& s = out.sample;
  s.ix = ix;
  s.iy = iy;
  s.x_mm = x_mm;
  s.y_mm = y_mm;
  // The point is the sample's with a registration: the stage goes where it lies.
  const Array2 stage_xy = stage_xy_mm(config_.calibration, x_mm, y_mm);
  if (config_.calibration.sample_frame) {
    s.stage_x_mm = stage_xy[0];
    s.stage_y_mm = stage_xy[1];
  }
  s.theta_l_rad = psi_.theta_L_rad;
  s.delta_rad = psi_.delta_rad;
  s.started_s = elapsed_s(rig_.clock);
  s.contact_method = probe.method == ProbeMethod::kCurve ? "fit" : "threshold";
  return probe_at_stage(std::move(out), stage_xy, tare, std::nullopt, held, /*follow_slope=*/true);
}

bool ProbeCycle::stroke_stays_in_travel(double stage_x_mm, double stage_y_mm,
                                        const core::Vector3& n_S) const {
  // The stroke's lateral reach either side of the point: its whole length, lead to overshoot,
  // with room for a contact found after a threshold search.
  const ProbeConfig& probe = config_.probe;
  const double length_mm = probe.curve_lead_mm + kThresholdPreIndentMm + probe.depth_mm + kStrokeOvershootMm;
  const double reach_mm = length_mm * n_S.head<2>().norm() / n_S.z();
  const auto [lo_m, hi_m] = rig_.stage.travel_m();
  const core::Vector3 lo = core::m_to_mm(lo_m);
  const core::Vector3 hi = core::m_to_mm(hi_m);
  return stage_x_mm - reach_mm >= lo(0) && stage_x_mm + reach_mm <= hi(0) && stage_y_mm - reach_mm >= lo(1) &&
         stage_y_mm + reach_mm <= hi(1);
}

Expected<ProbeOutcome> ProbeCycle::probe_at_stage(ProbeOutcome out, const Array2& stage_xy, bool tare,
                                                  std::optional<double> predicted_contact_z_mm, bool* held,
                                                  bool follow_slope, double prediction_margin_mm) {
  const ProbeConfig& probe = config_.probe;
  storage::SampleRecord& s = out.sample;
  // The curve around the predicted contact, or the neighbour's fitted one, without a search.
  const std::optional<double> expected_contact =
      predicted_contact_z_mm ? predicted_contact_z_mm : last_contact_z_mm_;
  aim_prior(stage_xy[0], stage_xy[1], follow_slope);
  // A prediction less sure than this is searched from rather than stroked around: a stroke
  // longer by twice the margin reaches that much deeper past a contact that lies above it (on a
  // 40 mm dome's crest 1 mm above a plane's prediction, the load cells saturated).
  constexpr double kMaxStrokeMarginMm = 0.6;
  if (probe.method == ProbeMethod::kCurve && expected_contact && prediction_margin_mm <= kMaxStrokeMarginMm) {
    const double expected = *expected_contact;
    const double margin_mm = predicted_contact_z_mm ? prediction_margin_mm : 0.0;
    if (auto st = arrive(stage_xy[0], stage_xy[1], tare, predicted_contact_z_mm, margin_mm); !st)
      return st.error();
    if (tare_tau_N_) s.tau_before_g = to_grams(*tare_tau_N_);
    bool conclusive = false;
    auto measured = measure_curve(out, expected - probe.curve_lead_mm - margin_mm,
                                  expected + probe.depth_mm + kStrokeOvershootMm + margin_mm, &conclusive,
                                  held, /*widened=*/margin_mm > 0.0);
    if (!measured || conclusive || *held || measured->stopped) return measured;
    tare = false;  // just taken
  }

  double contact_z = 0.0;
  ForceReading at_contact;
  // The curve strokes around a coarse crossing as around a fine one, its start further up by
  // half a coarse step: interpolated between steps of probe.depth_mm through +-10 g of noise the
  // crossing scatters by about 0.2 mm (on 30 kPa it lay 0.74 mm past the contact, 0.19 mm past
  // the pre-indent).
  const bool blind = !predicted_contact_z_mm && !last_contact_z_mm_;
  const double crossing_margin_mm = blind ? 0.5 * probe.depth_mm : 0.0;
  auto found =
      approach(stage_xy[0], stage_xy[1], tare, predicted_contact_z_mm, &contact_z, &at_contact,
               probe.method == ProbeMethod::kCurve ? BlindSearch::kCoarse : BlindSearch::kCoarseThenFine);
  if (!found) return found.error();
  if (tare_tau_N_) s.tau_before_g = to_grams(*tare_tau_N_);

  switch (*found) {
    case SearchResult::kNoContact: return finish(std::move(out), flags::kNoContact);
    case SearchResult::kSafety: return finish(std::move(out), flags::kSafetyLimit);
    case SearchResult::kSaturated: return finish(std::move(out), flags::kSaturated);
    case SearchResult::kStopped: {
      out.stopped = true;
      if (auto st = retract(); !st) return st.error();
      return out;
    }
    case SearchResult::kContact: break;
  }
  if (probe.method == ProbeMethod::kThreshold) return measure_at_threshold(std::move(out), contact_z, held);

  // The crossing triggers the curve: the contact lies above it by the force's pre-indent.
  bool conclusive = false;
  auto measured = measure_curve(std::move(out),
                                contact_z - kThresholdPreIndentMm - probe.curve_lead_mm - crossing_margin_mm,
                                contact_z + probe.depth_mm + kStrokeOvershootMm, &conclusive, held);
  if (!measured || conclusive || *held || measured->stopped) return measured;
  // Even around the crossing the curve did not show its contact: nothing to fit.
  return finish(std::move(*measured), flags::kNoContact);
}

Expected<ProbeOutcome> ProbeCycle::measure_curve(ProbeOutcome out, double from_z_mm, double to_z_mm,
                                                 bool* conclusive, bool* held, bool widened) {
  const ProbeConfig& probe = config_.probe;
  storage::SampleRecord& s = out.sample;
  *conclusive = false;
  const double z_max = core::m_to_mm(rig_.stage.travel_m().second(2));
  to_z_mm = std::min(to_z_mm, z_max);
  // The stroke runs along the surface's normal (contact_slope.hpp: a vertical stroke on a slope
  // slides, and the friction reads as normal force) over the stage Z range asked for, through
  // the point itself where it reads the force at depth (kStrokeOvershootMm before its end), so
  // that the number lands where a vertical stroke's would. The press coordinate of the curve is
  // the distance along it from its start.
  const core::Vector3 n_S = stroke_normal_S_;
  const core::Vector3 point_mm(position_mm_(0), position_mm_(1), to_z_mm - kStrokeOvershootMm);
  core::Vector3 from_mm = point_mm + ((from_z_mm - point_mm(2)) / n_S.z()) * n_S;
  from_mm(2) = from_z_mm;
  if (auto st = move_to_mm(from_mm, travel_feed_mm_per_min_); !st) return st.error();
  const core::Vector3 point_S_m = core::mm_to_m(point_mm);
  const core::Vector3 from_S_m = core::mm_to_m(from_mm);
  const double stroke_m = core::mm_to_m(to_z_mm - from_z_mm) / n_S.z();
  const core::Vector3 to_S_m = from_S_m + stroke_m * n_S;
  const std::uint64_t holds_before = rig_.stage.holds_seen();
  auto start = rig_.stage.report();
  if (!start) return start.error();
  StreamedMoveOptions options;
  options.safety_force_limit_N = core::grams_to_newtons(probe.safety_force_limit_g);
  const double feed_mm_per_min = stroke_feed_.feed_mm_per_min();
  auto moved = streamed_move(
      rig_, *start, to_S_m, feed_mm_per_min,
      [this](const core::Vector3& tau_N) { return sense_wrench(tau_N); }, options,
      [this] { return stop_requested(); });
  position_stale_ = true;  // the stroke may have ended anywhere on its way
  if (!moved) return moved.error();
  if (moved->stopped) {
    out.stopped = true;
    if (auto st = retract(); !st) return st.error();
    return out;
  }
  // A halt at the force limit is a feed hold of our own: it ends the curve, flagged, whatever
  // the stage reports of holds.
  const bool halted = moved->saturation || moved->over_limit;
  if (!halted) {
    if (auto still_held = rig_.stage.poll_hold(); !still_held) return still_held.error();
    if (rig_.stage.holds_seen() != holds_before) {
      // The stroke was interrupted: measure again (the retract waits for the cycle start).
      *held = true;
      if (auto st = retract(); !st) return st.error();
      return out;
    }
  }

  std::vector<core::CurvePoint> points;
  std::vector<ForceReading> forces;
  points.reserve(moved->readings.size());
  forces.reserve(moved->readings.size());
  out.curve.reserve(moved->readings.size());
  moved->for_each_on_track([&](const StreamedReading& r) {
    const ForceReading f = reading(r.tau_N, r.wrench);
    const core::Vector3 p_S_m = moved->track.position_at(r.acted);
    points.push_back({(p_S_m - from_S_m).dot(n_S), f.normal_N});
    forces.push_back(f);
    out.curve.push_back({seconds(r.acted), core::m_to_mm(p_S_m(2)), to_grams(r.tau_N), f.normal_N});
  });
  if (halted) {
    *conclusive = true;
    return finish(std::move(out), moved->saturation ? flags::kSaturated : flags::kSafetyLimit);
  }

  const core::ContactFitOptions fit_options = config_.curve_fit_options();
  core::ContactFit fit = core::fit_contact(points, indented_, fit_options);
  const double depth_m = core::mm_to_m(probe.depth_mm);
  // A stroke widened by a prediction's margin runs deeper past its contact than a probe's usual
  // one: fitted again to the usual part of its curve, every contact comes from the same depths
  // (over a stiff inclusion the deeper readings pull a fitted contact deeper still).
  const double usual_end_m = fit.z_contact_m + depth_m + core::mm_to_m(kStrokeOvershootMm);
  if (widened && fit.status != core::ContactFitStatus::kNoContact && !points.empty() &&
      points.back().z_m > usual_end_m) {
    std::vector<core::CurvePoint> usual;
    std::copy_if(points.begin(), points.end(), std::back_inserter(usual),
                 [&](const core::CurvePoint& p) { return p.z_m <= usual_end_m; });
    fit = core::fit_contact(usual, indented_, fit_options);
  }
  const double window_m = core::mm_to_m(kReadOffHalfWindowMm);
  // The stroke holds the contact when it has baseline before it and reaches the depth past it.
  const bool placed = fit.status != core::ContactFitStatus::kNoContact &&
                      fit.z_contact_m >= 0.5 * core::mm_to_m(probe.curve_lead_mm) &&
                      fit.z_contact_m + depth_m + window_m <= stroke_m + 1e-9;
  if (!placed) {
    // Missed: the caller searches and strokes again from where this one ended.
    out.curve.clear();
    return out;
  }
  *conclusive = true;
  // The contact's stage Z at the point itself: the stroke met the surface s_c along n from its
  // start, beside the point by the stroke's lateral offset there, over which the surface's
  // height changes by its gradient -n_xy / n_z.
  const core::Vector3 contact_S_m = from_S_m + fit.z_contact_m * n_S;
  const Eigen::Vector2d beside_m = contact_S_m.head<2>() - point_S_m.head<2>();
  s.contact_z_mm = core::m_to_mm(contact_S_m(2) + beside_m.dot(n_S.head<2>()) / n_S.z());
  s.contact_sigma_mm = core::m_to_mm(fit.contact_sigma_m);
  stroke_feed_.add(feed_mm_per_min, s.contact_sigma_mm);
  s.baseline_n = fit.baseline_n;
  s.fit_rms_n = fit.rms_n;
  if (!fit.fitted()) return finish(std::move(out), flags::kTooNoisy);
  last_contact_z_mm_ = s.contact_z_mm;
  slope_.add(point_mm(0), point_mm(1), s.contact_z_mm);

  const double force_n = core::force_at_depth_n(points, fit, depth_m, window_m);
  if (!std::isfinite(force_n)) return finish(std::move(out), flags::kTooNoisy);
  // tau and the force vector: the readings in the read-off window, averaged.
  core::Vector3 tau = core::Vector3::Zero();
  core::Vector3 F = core::Vector3::Zero();
  double residual = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (std::abs(points[i].z_m - (fit.z_contact_m + depth_m)) > window_m) continue;
    tau += forces[i].tau_N;
    F += forces[i].F_T_B;
    residual += forces[i].residual;
    ++n;
  }
  if (n > 0) {
    s.tau_contact_g = to_grams(tau / n);
    s.force_n = {F(0) / n, F(1) / n, F(2) / n};
    s.residual = residual / n;
  }
  s.depth_mm = probe.depth_mm;
  s.normal_force_n = force_n;
  s.stiffness_n_per_mm = force_n / probe.depth_mm;
  s.modulus_kpa = fit.modulus_pa * 1e-3;
  if (auto st = retract(); !st) return st.error();
  s.finished_s = elapsed_s(rig_.clock);
  return out;
}

Expected<ProbeOutcome> ProbeCycle::measure_at_threshold(ProbeOutcome out, double contact_z, bool* held) {
  const ProbeConfig& probe = config_.probe;
  storage::SampleRecord& s = out.sample;
  s.contact_z_mm = contact_z;
  last_contact_z_mm_ = contact_z;

  // Indent by the probe depth from contact, settle, measure.
  const std::uint64_t holds_before = rig_.stage.holds_seen();
  if (auto st = move_z(contact_z + probe.depth_mm, probe.approach_feed_mm_per_min); !st) return st.error();
  if (!settle(probe.settle_s)) {
    out.stopped = true;
    if (auto st = retract(); !st) return st.error();
    return out;
  }
  auto r = read_force(probe.readings);
  if (!r) return r.error();
  if (auto still_held = rig_.stage.poll_hold(); !still_held) return still_held.error();
  if (rig_.stage.holds_seen() != holds_before) {
    // The indentation or the settling was interrupted: measure again (the retract waits
    // for the operator's cycle start).
    *held = true;
    if (auto st = retract(); !st) return st.error();
    return out;
  }
  if (r->saturated) return finish(std::move(out), flags::kSaturated);
  if (over_safety_limit(*r)) return finish(std::move(out), flags::kSafetyLimit);

  s.depth_mm = probe.depth_mm;
  s.tau_contact_g = to_grams(r->tau_N);
  s.force_n = {r->F_T_B(0), r->F_T_B(1), r->F_T_B(2)};
  s.normal_force_n = r->normal_N;
  s.stiffness_n_per_mm = r->normal_N / probe.depth_mm;
  s.residual = r->residual;
  if (auto st = retract(); !st) return st.error();
  s.finished_s = elapsed_s(rig_.clock);
  return out;
}

}  // namespace palp::scan

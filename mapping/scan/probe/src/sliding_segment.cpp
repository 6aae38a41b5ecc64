#include "palp/mapping/scan/probe/sliding_segment.hpp"

#include <cmath>
#include <iterator>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "palp/core/notation.hpp"
#include "palp/core/wrench_prior.hpp"
#include "palp/mapping/scan/probe/streamed_move.hpp"

namespace palp::scan {
namespace {

using devices::Expected;
using devices::StageReport;

// Below this share of the sliding feed a reading taken in a hold stood in it.
constexpr double kHeldSpeedFraction = 0.2;

}  // namespace

SlidingSegment::SlidingSegment(rig::Rig rig, const core::RobotParameters& params,
                               const core::Configuration& psi, const core::Matrix3& R_BS,
                               std::optional<core::Vector3> tare_tau_N, SlidingOptions options)
    : rig_(rig),
      sensor_(params),
      psi_(psi),
      R_BS_(R_BS),
      tare_tau_N_(std::move(tare_tau_N)),
      options_(options) {}

Expected<SlidingOutcome> SlidingSegment::slide(const core::Vector3& to_S_m, double feed_mm_per_min,
                                               const core::Vector3& normal_S) {
  if (!(feed_mm_per_min > 0.0) || !std::isfinite(feed_mm_per_min))
    throw std::invalid_argument(
        fmt::format("sliding: the feed must be positive, got {} mm/min", feed_mm_per_min));
  if (!normal_S.allFinite() || std::abs(normal_S.norm() - 1.0) > 1e-6)
    throw std::invalid_argument("sliding: the surface normal must be a unit vector");
  auto start = rig_.stage.report();
  if (!start) return start.error();
  const core::Vector3 travel_S = to_S_m - start->p_SO_S;
  // The sliding direction: the motion's part in the tangent plane.
  const core::Vector3 tangent_S = travel_S - travel_S.dot(normal_S) * normal_S;
  if (!(tangent_S.norm() > 1e-9))
    throw std::invalid_argument(
        fmt::format("sliding: the segment ({:.4f}, {:.4f}, {:.4f}) m does not move along "
                    "the surface",
                    travel_S.x(), travel_S.y(), travel_S.z()));
  const core::Vector3 n_n_B = R_BS_ * normal_S;
  const core::Vector3 n_t_B = R_BS_ * tangent_S.normalized();
  // Eq. (21): force in span{n_n, n_t}, no moment.
  const core::WrenchPrior prior = core::WrenchPrior::point_contact_with_friction(n_n_B, n_t_B);

  const StreamedMoveOptions move_options{options_.report_period, options_.stall_timeout,
                                         options_.safety_force_limit_N, options_.stage};
  auto moved = streamed_move(
      rig_, *start, to_S_m, feed_mm_per_min,
      [&](const core::Vector3& tau_N) { return sensor_.sense(psi_, tau_N, prior, tare_tau_N_); },
      move_options, [this] { return stop_requested(); });
  if (!moved) return moved.error();
  if (moved->saturation) return *moved->saturation;

  const double feed_m_per_s = core::mm_to_m(core::per_min_to_per_s(feed_mm_per_min));
  SlidingOutcome out;
  out.reports = moved->reports;
  out.over_limit = moved->over_limit;
  out.stopped = moved->stopped;
  out.peak_force_N = moved->peak_force_N;
  // Readings whose force acted while the stage moved; those before the start or after the
  // stage was seen standing at the end show no sliding.
  auto last_report = out.reports.begin();
  moved->for_each_on_track([&](const StreamedReading& a) {
    while (std::next(last_report) != out.reports.end() && std::next(last_report)->time <= a.acted)
      ++last_report;
    SlidingReading s;
    s.time = a.acted;
    s.p_SO_S = moved->track.position_at(a.acted);
    s.v_S = moved->track.velocity_at(a.acted);
    s.tau_N = a.tau_N;
    s.F_T_B = a.wrench.force_B();
    s.normal_N = s.F_T_B.dot(n_n_B);
    s.friction_N = s.F_T_B.dot(n_t_B);
    s.residual = a.wrench.residual;
    s.n_n_B = n_n_B;
    s.n_t_B = n_t_B;
    // Held: the stage reported a hold and stood (or crept) then. The report that ends a hold
    // comes up to a period after the release, when the stage is sliding again (1 mm of it at
    // 200 mm/s^2): those readings slide, and the grid point there keeps them.
    s.held =
        last_report->motion == StageReport::Motion::kHeld && s.v_S.norm() < kHeldSpeedFraction * feed_m_per_s;
    out.readings.push_back(s);
  });
  return out;
}

void SlidingSegment::resense(SlidingReading& reading, const core::Vector3& tare_tau_N) const {
  const core::WrenchPrior prior =
      core::WrenchPrior::point_contact_with_friction(reading.n_n_B, reading.n_t_B);
  const core::SensedWrench w = sensor_.sense(psi_, reading.tau_N, prior, tare_tau_N);
  reading.F_T_B = w.force_B();
  reading.normal_N = reading.F_T_B.dot(reading.n_n_B);
  reading.friction_N = reading.F_T_B.dot(reading.n_t_B);
  reading.residual = w.residual;
}

}  // namespace palp::scan

#include "palp/mapping/scan/probe/stage_track.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "palp/mapping/rig/clock_seconds.hpp"

namespace palp::scan {
namespace {

using rig::detail::seconds;

}  // namespace

void StageTrack::add(std::chrono::nanoseconds time, const core::Vector3& p_SO_S, bool standing_still) {
  if (!p_SO_S.allFinite()) throw std::invalid_argument("stage track: the reported position must be finite");
  const double t = seconds(time);
  if (!points_.empty()) {
    if (t < points_.back().t_s)
      throw std::invalid_argument(
          fmt::format("stage track: a report at {} s came after one at {} s", t, points_.back().t_s));
    if (t == points_.back().t_s) {
      points_.back() = {t, p_SO_S, standing_still};
      return;
    }
  }
  points_.push_back({t, p_SO_S, standing_still});
}

std::chrono::nanoseconds StageTrack::first_time() const {
  if (points_.empty()) throw std::logic_error("stage track: no report");
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(points_.front().t_s));
}

std::chrono::nanoseconds StageTrack::last_time() const {
  if (points_.empty()) throw std::logic_error("stage track: no report");
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(points_.back().t_s));
}

core::Vector3 StageTrack::slope(std::size_t i) const {
  const Point& p = points_[i];
  if (p.still || points_.size() < 2) return core::Vector3::Zero();
  const std::size_t a = i == 0 ? 0 : i - 1;
  const std::size_t b = std::min(i + 1, points_.size() - 1);
  return (points_[b].p - points_[a].p) / (points_[b].t_s - points_[a].t_s);
}

std::size_t StageTrack::interval(double t_s) const {
  const auto it = std::upper_bound(points_.begin(), points_.end(), t_s,
                                   [](double t, const Point& p) { return t < p.t_s; });
  const auto after = static_cast<std::size_t>(it - points_.begin());
  return std::clamp<std::size_t>(after, 1, points_.size() - 1) - 1;
}

StageTrack::Piece StageTrack::piece(double t_s) const {
  const std::size_t i = interval(t_s);
  const double h = points_[i + 1].t_s - points_[i].t_s;
  return {i, h, (t_s - points_[i].t_s) / h};
}

core::Vector3 StageTrack::position_at(std::chrono::nanoseconds time) const {
  if (points_.empty()) throw std::logic_error("stage track: no report");
  const double t = seconds(time);
  if (points_.size() == 1 || t <= points_.front().t_s) return points_.front().p;
  if (t >= points_.back().t_s) return points_.back().p;
  const auto [i, h, s] = piece(t);
  const double s2 = s * s;
  const double s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * points_[i].p + (s3 - 2 * s2 + s) * h * slope(i) +
         (-2 * s3 + 3 * s2) * points_[i + 1].p + (s3 - s2) * h * slope(i + 1);
}

core::Vector3 StageTrack::velocity_at(std::chrono::nanoseconds time) const {
  if (points_.empty()) throw std::logic_error("stage track: no report");
  const double t = seconds(time);
  if (points_.size() == 1 || t <= points_.front().t_s || t >= points_.back().t_s)
    return core::Vector3::Zero();
  const auto [i, h, s] = piece(t);
  const double s2 = s * s;
  // d/dt of position_at's Hermite form.
  return ((6 * s2 - 6 * s) * points_[i].p + (-6 * s2 + 6 * s) * points_[i + 1].p) / h +
         (3 * s2 - 4 * s + 1) * slope(i) + (3 * s2 - 2 * s) * slope(i + 1);
}

}  // namespace palp::scan

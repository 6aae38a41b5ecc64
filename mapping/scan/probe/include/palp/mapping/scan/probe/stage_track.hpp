#pragma once
// The stage's path during a move, rebuilt from its stamped status reports
// (devices::StageReport), so that a load-cell reading taken between two reports gets the
// position the stage had when its force acted. Between reports the position follows a cubic
// Hermite curve whose slopes are the velocities at the reports: the secant through the two
// neighbours, zero where the stage reported standing still. A chord would cut the corners
// where the stage accelerates at a row's ends (0.25 mm at 10 mm/s and 200 mm/s^2, more than
// the error a map can take); the Hermite curve follows them to a few hundredths of a mm.

#include <chrono>
#include <vector>

#include "palp/core/types.hpp"

namespace palp::scan {

class StageTrack {
 public:
  // Reports in time order. A report at the time of the previous one replaces it; an earlier
  // one throws std::invalid_argument (as does a non-finite position).
  void add(std::chrono::nanoseconds time, const core::Vector3& p_SO_S, bool standing_still);

  [[nodiscard]] bool empty() const { return points_.empty(); }
  [[nodiscard]] std::size_t size() const { return points_.size(); }
  [[nodiscard]] std::chrono::nanoseconds first_time() const;
  [[nodiscard]] std::chrono::nanoseconds last_time() const;

  // Position (m) and velocity (m/s) at `time`; before the first report the first position,
  // after the last the last (standing still). Throws std::logic_error when empty.
  [[nodiscard]] core::Vector3 position_at(std::chrono::nanoseconds time) const;
  [[nodiscard]] core::Vector3 velocity_at(std::chrono::nanoseconds time) const;

 private:
  struct Point {
    double t_s;
    core::Vector3 p;
    bool still;
  };
  // Slope at point i (m/s).
  [[nodiscard]] core::Vector3 slope(std::size_t i) const;
  // The interval [i, i + 1] containing t_s, with t_s inside the track's span.
  [[nodiscard]] std::size_t interval(double t_s) const;
  // That interval, its length h (s) and where t_s lies in it, s in [0, 1].
  struct Piece {
    std::size_t i;
    double h;
    double s;
  };
  [[nodiscard]] Piece piece(double t_s) const;

  std::vector<Point> points_;
};

}  // namespace palp::scan

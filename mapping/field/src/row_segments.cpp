#include "palp/mapping/field/row_segments.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace palp::field {
namespace {

// The stage cannot move less than its resolution (GRBL: 0.001 mm): a segment is never cut
// shorter, whatever the surface.
constexpr double kShortestSegmentMm = 1e-3;
// At least this many error samples per segment, however short.
constexpr int kMinSamples = 16;

struct Worst {
  double error_mm = 0.0;
  double x_mm = 0.0;
  double y_mm = 0.0;
};

double planar_distance_mm(double ax, double ay, double bx, double by) { return std::hypot(bx - ax, by - ay); }

int sample_count(double length_mm, double step_mm) {
  return std::max(kMinSamples, static_cast<int>(std::ceil(length_mm / step_mm)));
}

Worst worst_point(const FittedSurface& surface, const RowWaypoint& a, const RowWaypoint& b, double depth_mm,
                  double step_mm) {
  Worst w;
  const int samples = sample_count(planar_distance_mm(a.x_mm, a.y_mm, b.x_mm, b.y_mm), step_mm);
  for (int i = 1; i < samples; ++i) {
    const double t = static_cast<double>(i) / samples;
    const double x = a.x_mm + t * (b.x_mm - a.x_mm);
    const double y = a.y_mm + t * (b.y_mm - a.y_mm);
    const double chord = a.z_mm + t * (b.z_mm - a.z_mm);
    const double error = std::abs(surface.height_mm(x, y) + depth_mm - chord);
    if (error > w.error_mm) w = {error, x, y};
  }
  return w;
}

void check_finite(const char* name, double v) {
  if (!std::isfinite(v))
    throw std::invalid_argument(fmt::format("segment_row: {} = {} is not finite", name, v));
}

}  // namespace

void RowSegmentOptions::validate() const {
  if (!(max_depth_error_mm > 0.0 && max_depth_error_mm <= 5.0)) {
    throw std::invalid_argument(
        fmt::format("continuous.max_depth_error_mm = {}: must be in (0, 5] mm", max_depth_error_mm));
  }
  if (!(sample_step_mm > 0.0 && sample_step_mm <= 1.0)) {
    throw std::invalid_argument(
        fmt::format("continuous.depth_error_sample_step_mm = {}: must be in (0, 1] mm", sample_step_mm));
  }
}

double segment_depth_error_mm(const FittedSurface& surface, const RowWaypoint& a, const RowWaypoint& b,
                              double depth_mm, double sample_step_mm) {
  return worst_point(surface, a, b, depth_mm, sample_step_mm).error_mm;
}

std::vector<RowWaypoint> segment_row(const FittedSurface& surface, double x0_mm, double x1_mm, double y_mm,
                                     double depth_mm, const RowSegmentOptions& options) {
  check_finite("x0_mm", x0_mm);
  check_finite("x1_mm", x1_mm);
  check_finite("y_mm", y_mm);
  return segment_line(surface, x0_mm, y_mm, x1_mm, y_mm, depth_mm, options);
}

std::vector<RowWaypoint> segment_line(const FittedSurface& surface, double x0_mm, double y0_mm, double x1_mm,
                                      double y1_mm, double depth_mm, const RowSegmentOptions& options) {
  options.validate();
  check_finite("x0_mm", x0_mm);
  check_finite("y0_mm", y0_mm);
  check_finite("x1_mm", x1_mm);
  check_finite("y1_mm", y1_mm);
  check_finite("depth_mm", depth_mm);
  if (depth_mm < 0.0) {
    throw std::invalid_argument(
        fmt::format("segment_row: depth_mm = {} is negative (+Z presses in)", depth_mm));
  }
  const auto on_surface = [&](double x, double y) {
    return RowWaypoint{x, y, surface.height_mm(x, y) + depth_mm};
  };

  // Depth-first: `pending` holds the segments still to check, the nearest to the start on top.
  std::vector<RowWaypoint> out{on_surface(x0_mm, y0_mm)};
  std::vector<RowWaypoint> pending{on_surface(x1_mm, y1_mm)};
  while (!pending.empty()) {
    const RowWaypoint& a = out.back();
    const RowWaypoint b = pending.back();
    const Worst w = worst_point(surface, a, b, depth_mm, options.sample_step_mm);
    const bool splittable = planar_distance_mm(a.x_mm, a.y_mm, w.x_mm, w.y_mm) >= kShortestSegmentMm &&
                            planar_distance_mm(w.x_mm, w.y_mm, b.x_mm, b.y_mm) >= kShortestSegmentMm;
    if (w.error_mm > options.max_depth_error_mm && splittable) {
      pending.push_back(on_surface(w.x_mm, w.y_mm));
    } else {
      out.push_back(b);
      pending.pop_back();
    }
  }
  return out;
}

}  // namespace palp::field

#pragma once
// A sliding row at a constant depth into a fitted surface, as straight stage moves: the row
// from (x0, y) to (x1, y) in S runs at z(x, y) = surface(x, y) + depth, and a straight move
// between two waypoints on that offset surface is off it by the chord's sag in between. The
// row is split until every segment's depth error, max |surface(x, y) + depth - z_segment(x)|
// along it, is at most max_depth_error_mm: a level or tilted row (a plane) is one segment, a
// curved one as many as its curvature needs (the sag of a chord of length L over a curvature
// c is about c L^2 / 8).
//
// The split is greedy: a segment whose error is too large is cut at its worst point (which
// lies on the offset surface, so the waypoints all do), and both halves are checked again.
// The error is evaluated every sample_step_mm along the segment; between two samples the
// true error can exceed the sampled one by at most c h^2 / 8, 3e-4 mm for a curvature of
// 1/mm at the default 0.05 mm, far below any sensible bound.
//
// Options as they will be read from the scan config:
// | key                              | default | unit | meaning |
// |----------------------------------|---------|------|---------|
// | continuous.max_depth_error_mm    | 0.05    | mm   | largest depth error of a straight segment, (0, 5] |

#include <vector>

#include "palp/mapping/field/surface_fit.hpp"

namespace palp::field {

struct RowSegmentOptions {
  double max_depth_error_mm = 0.05;  // continuous.max_depth_error_mm
  double sample_step_mm = 0.05;      // spacing of the error samples along a segment, (0, 1]
  // Throws std::invalid_argument naming the key (continuous.max_depth_error_mm, or
  // continuous.depth_error_sample_step_mm) and its value.
  void validate() const;
};

// One waypoint in S (mm), on the offset surface.
struct RowWaypoint {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double z_mm = 0.0;
};

// The waypoints from x0 to x1 (either direction), first and last at the row's ends, so
// waypoints.size() - 1 segments. Throws std::invalid_argument for a non-finite x0, x1, y or
// depth, a negative depth (the depth presses into the sample: +Z), or invalid options.
std::vector<RowWaypoint> segment_row(const FittedSurface& surface, double x0_mm, double x1_mm, double y_mm,
                                     double depth_mm, const RowSegmentOptions& options = {});

// The same for any straight line in the XY plane, from (x0, y0) to (x1, y1): rows along y
// are columns of the grid.
std::vector<RowWaypoint> segment_line(const FittedSurface& surface, double x0_mm, double y0_mm, double x1_mm,
                                      double y1_mm, double depth_mm, const RowSegmentOptions& options = {});

// The largest depth error of the straight move from a to b (both on the offset surface),
// sampled every sample_step_mm: what segment_row bounds.
double segment_depth_error_mm(const FittedSurface& surface, const RowWaypoint& a, const RowWaypoint& b,
                              double depth_mm, double sample_step_mm);

}  // namespace palp::field

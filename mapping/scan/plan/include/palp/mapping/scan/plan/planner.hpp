#pragma once
// The raster plan of a scan: grid points at the step over the region in serpentine
// order (rows along x, alternating direction, so consecutive points are one step apart),
// and an estimate of the physical duration from the stage's rates and accelerations and
// the probe cycle's times. Pure computation: no device is touched.
//
// Duration model (per point, all moves trapezoidal per axis, a multi-axis move takes as
// long as its slowest axis, each move starts and ends at rest):
//   lateral move of one step at the rapid rate (at clearance height)
//   + tare (tare.readings / loadcells.rate_hz) when the tare policy asks for it
//   + contact search over probe.clearance_mm in probe.approach_step_mm steps at
//     probe.approach_feed_mm_per_min, one load-cell reading after each step
//   + indentation of probe.depth_mm at the approach feed + probe.settle_s
//   + probe.readings / loadcells.rate_hz
//   + retract of depth + clearance at the rapid Z rate.
// It assumes the surface is where the previous contact was (a smooth sample) and leaves
// out the first search from region.safe_z_mm.

#include <vector>

#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {

struct PlannedPoint {
  int ix = 0;
  int iy = 0;
  double x_mm = 0.0;  // stage MPos
  double y_mm = 0.0;
};

struct BoundingBox {
  double x_min_mm = 0.0;
  double x_max_mm = 0.0;
  double y_min_mm = 0.0;
  double y_max_mm = 0.0;
};

struct DurationEstimate {
  double lateral_s = 0.0;  // moves between points
  double search_s = 0.0;   // contact search
  double indent_s = 0.0;   // indentation, settling and readings
  double retract_s = 0.0;
  double tare_s = 0.0;
  double total_s = 0.0;
  double per_point_s = 0.0;  // total / points
};

struct ScanPlan {
  int nx = 0;
  int ny = 0;
  double step_mm = 1.0;
  std::vector<PlannedPoint> points;  // in probe order
  BoundingBox bounds;
  double lateral_travel_mm = 0.0;  // XY path length through the points
  int tares = 0;
  DurationEstimate duration;
};

// nx * ny points, row iy = 0 first; even rows go +x, odd rows -x.
std::vector<PlannedPoint> serpentine_grid(const RegionConfig& region);

// Time to move `distance_mm` from rest to rest with a trapezoidal (or triangular) speed
// profile limited by `max_rate_mm_per_min` and `acceleration_mm_per_s2`.
double trapezoidal_move_s(double distance_mm, double max_rate_mm_per_min, double acceleration_mm_per_s2);

// A straight move of the stage between two points (mm): the slowest axis' trapezoid at
// `feed_mm_per_min` capped per axis by the stage's max rate.
double stage_move_s(const Array3& from_mm, const Array3& to_mm, const StageLimits& stage,
                    double feed_mm_per_min);

// How many tares a raster of `plan`'s shape does under `policy`.
int tare_count(TarePolicy policy, int nx, int ny);

// One contact search as plan_scan estimates it: from the clearance down to contact in
// probe.approach_step_mm steps at the approach feed, a load-cell reading after each.
double contact_search_s(const ScanConfig& config);
// The curve method's stroke (probe_cycle.hpp): curve_lead_mm above the expected contact to
// kStrokeOvershootMm past the depth at curve_feed; `after_search` starts it kThresholdPreIndentMm
// higher still, above a threshold crossing.
double curve_stroke_s(const ScanConfig& config, bool after_search);

ScanPlan plan_scan(const ScanConfig& config);

}  // namespace palp::scan

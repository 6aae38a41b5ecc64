#include "palp/mapping/scan/plan/planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "palp/core/notation.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"

namespace palp::scan {

std::vector<PlannedPoint> serpentine_grid(const RegionConfig& region) {
  const int nx = region.nx();
  const int ny = region.ny();
  std::vector<PlannedPoint> points;
  points.reserve(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  for (int iy = 0; iy < ny; ++iy) {
    for (int k = 0; k < nx; ++k) {
      const int ix = (iy % 2 == 0) ? k : nx - 1 - k;
      points.push_back(
          {ix, iy, region.origin_mm[0] + ix * region.step_mm, region.origin_mm[1] + iy * region.step_mm});
    }
  }
  return points;
}

double trapezoidal_move_s(double distance_mm, double max_rate_mm_per_min, double acceleration_mm_per_s2) {
  if (!(max_rate_mm_per_min > 0.0) || !(acceleration_mm_per_s2 > 0.0)) {
    throw std::invalid_argument("trapezoidal_move_s: rate and acceleration must be positive");
  }
  const double d = std::abs(distance_mm);
  if (d == 0.0) return 0.0;
  const double v = core::per_min_to_per_s(max_rate_mm_per_min);  // mm/s
  const double a = acceleration_mm_per_s2;
  const double ramp_distance = v * v / a;                 // accelerating plus braking
  if (d <= ramp_distance) return 2.0 * std::sqrt(d / a);  // triangular: never reaches v
  return 2.0 * v / a + (d - ramp_distance) / v;
}

double stage_move_s(const Array3& from_mm, const Array3& to_mm, const StageLimits& stage,
                    double feed_mm_per_min) {
  double t = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const double rate = std::min(feed_mm_per_min, stage.max_rate_mm_per_min[i]);
    t = std::max(t, trapezoidal_move_s(to_mm[i] - from_mm[i], rate, stage.acceleration_mm_per_s2[i]));
  }
  return t;
}

int tare_count(TarePolicy policy, int nx, int ny) {
  switch (policy) {
    case TarePolicy::kEveryPoint: return nx * ny;
    case TarePolicy::kEveryRow: return ny;
    case TarePolicy::kOnce: return 1;
    case TarePolicy::kNever: return 0;
  }
  return 0;
}

double contact_search_s(const ScanConfig& config) {
  const ProbeConfig& probe = config.probe;
  const double feed = std::min(probe.approach_feed_mm_per_min, config.stage.max_rate_mm_per_min[2]);
  const double steps = std::ceil(probe.clearance_mm / probe.approach_step_mm - 1e-9);
  return steps * (trapezoidal_move_s(probe.approach_step_mm, feed, config.stage.acceleration_mm_per_s2[2]) +
                  1.0 / config.loadcells.rate_hz);
}

// At probe.curve_feed_mm_per_min: a contact target (probe.curve_contact_sigma_mm) can only slow
// the strokes, by as much as the sample asks, so with one this is the shortest they take.
double curve_stroke_s(const ScanConfig& config, bool after_search) {
  const ProbeConfig& probe = config.probe;
  const double feed = std::min(probe.curve_feed_mm_per_min, config.stage.max_rate_mm_per_min[2]);
  const double length_mm = probe.curve_lead_mm + (after_search ? kThresholdPreIndentMm : 0.0) +
                           probe.depth_mm + kStrokeOvershootMm;
  return trapezoidal_move_s(length_mm, feed, config.stage.acceleration_mm_per_s2[2]);
}

ScanPlan plan_scan(const ScanConfig& config) {
  const RegionConfig& region = config.region;
  const StageLimits& stage = config.stage;
  const ProbeConfig& probe = config.probe;
  ScanPlan plan;
  plan.nx = region.nx();
  plan.ny = region.ny();
  plan.step_mm = region.step_mm;
  plan.points = serpentine_grid(region);
  plan.bounds = {region.origin_mm[0], region.origin_mm[0] + (plan.nx - 1) * region.step_mm,
                 region.origin_mm[1], region.origin_mm[1] + (plan.ny - 1) * region.step_mm};

  const double rapid = std::numeric_limits<double>::infinity();  // capped by each axis' max rate
  DurationEstimate& d = plan.duration;
  for (std::size_t i = 1; i < plan.points.size(); ++i) {
    const PlannedPoint& a = plan.points[i - 1];
    const PlannedPoint& b = plan.points[i];
    plan.lateral_travel_mm += std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    d.lateral_s += stage_move_s({a.x_mm, a.y_mm, 0.0}, {b.x_mm, b.y_mm, 0.0}, stage, rapid);
  }

  const double n = static_cast<double>(plan.points.size());
  const double reading_s = 1.0 / config.loadcells.rate_hz;
  const double z_rate = stage.max_rate_mm_per_min[2];
  const double z_accel = stage.acceleration_mm_per_s2[2];
  const double feed = std::min(probe.approach_feed_mm_per_min, z_rate);
  const double search_s = contact_search_s(config);
  const double indent_s =
      trapezoidal_move_s(probe.depth_mm, feed, z_accel) + probe.settle_s + probe.readings * reading_s;
  const double retract_s = trapezoidal_move_s(probe.depth_mm + probe.clearance_mm, z_rate, z_accel);
  d.search_s = n * search_s;
  d.indent_s = n * indent_s;
  d.retract_s = n * retract_s;
  plan.tares = tare_count(config.tare.policy, plan.nx, plan.ny);
  d.tare_s = plan.tares * config.tare.readings * reading_s;
  d.total_s = d.lateral_s + d.search_s + d.indent_s + d.retract_s + d.tare_s;
  d.per_point_s = n > 0 ? d.total_s / n : 0.0;
  return plan;
}

}  // namespace palp::scan

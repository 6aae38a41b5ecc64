#pragma once
// One whole reading of a continuous scan's line (every value finite, as insert_line requires),
// for the tests and benchmarks that store lines: the tip at (x_mm, y_mm) at `time_s`, pressing
// 0.4 N, sliding with 0.05 N of friction.

#include "palp/storage/records.hpp"

namespace palp::testing {

inline storage::ReadingRecord sliding_reading(double time_s, double x_mm, double y_mm) {
  storage::ReadingRecord r;
  r.time_s = time_s;
  r.x_mm = r.stage_x_mm = x_mm;
  r.y_mm = r.stage_y_mm = y_mm;
  r.stage_z_mm = 24.8;
  r.tau_g = {40.0, 41.0, 42.0};
  r.force_n = {0.05, 0.01, 0.4};
  r.normal_force_n = 0.4;
  r.friction_force_n = 0.05;
  r.residual = 0.0001;
  return r;
}

}  // namespace palp::testing

#include "palp/mapping/scan/session/continuous_scan.hpp"

#include "palp/core/notation.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/scan/plan/planner.hpp"

namespace palp::scan {

using rig::detail::seconds;

std::vector<storage::ReadingRecord> reading_records(const ContinuousLine& line,
                                                    const CalibrationConfig& calibration) {
  std::vector<storage::ReadingRecord> out;
  out.reserve(line.readings.size());
  for (const SlidingReading& r : line.readings) {
    storage::ReadingRecord rec;
    rec.line_index = line.index;
    rec.time_s = seconds(r.time);
    const core::Vector3 p = core::m_to_mm(r.p_SO_S);
    rec.stage_x_mm = p.x();
    rec.stage_y_mm = p.y();
    rec.stage_z_mm = p.z();
    const Array2 k = scan_xy_mm(calibration, p.x(), p.y());
    rec.x_mm = k[0];
    rec.y_mm = k[1];
    for (int i = 0; i < 3; ++i) {
      rec.tau_g[static_cast<std::size_t>(i)] = core::newtons_to_grams(r.tau_N(i));
      rec.force_n[static_cast<std::size_t>(i)] = r.F_T_B(i);
    }
    rec.normal_force_n = r.normal_N;
    rec.friction_force_n = r.friction_N;
    rec.residual = r.residual;
    rec.flags = r.held ? storage::sample_flags::kFeedHold : 0u;
    out.push_back(rec);
  }
  return out;
}

}  // namespace palp::scan

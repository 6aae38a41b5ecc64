// Force-indentation curves: each probe's readings, stored with its sample (insert_sample).

#include <fmt/format.h>

#include "palp/storage/repository.hpp"
#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/error.hpp"
#include "sql_values.hpp"

namespace palp::storage {
using detail::column_real;

namespace {

CurveReadingRecord read_curve_reading(const sql::Statement& st, int first) {
  CurveReadingRecord r;
  r.time_s = st.column(first).real();
  r.stage_z_mm = st.column(first + 1).real();
  for (int i = 0; i < 3; ++i) r.tau_g[static_cast<std::size_t>(i)] = st.column(first + 2 + i).real();
  r.normal_force_n = st.column(first + 5).real();
  return r;
}

}  // namespace

std::vector<CurveReadingRecord> Repository::list_curve(std::int64_t sample_id) {
  try {
    sql::Statement st = db_.prepare(
        "SELECT time_s, stage_z_mm, tau_1_g, tau_2_g, tau_3_g, normal_force_n FROM curve_readings "
        "WHERE sample_id = ? ORDER BY id");
    st.bind(1, static_cast<int64_t>(sample_id));
    std::vector<CurveReadingRecord> out;
    while (st.step()) out.push_back(read_curve_reading(st, 0));
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), fmt::format("reading the curve of sample {}", sample_id));
  }
}

std::vector<ScanCurveReading> Repository::list_scan_curves(std::int64_t scan_id) {
  try {
    sql::Statement st = db_.prepare(
        "SELECT s.id, s.ix, s.iy, s.x_mm AS x_mm, s.y_mm AS y_mm, COALESCE(s.surface_z_mm, s.contact_z_mm) "
        "AS "
        "contact_z_mm, c.time_s, c.stage_z_mm, c.tau_1_g, "
        "c.tau_2_g, c.tau_3_g, c.normal_force_n FROM curve_readings c JOIN samples s ON "
        "s.id = c.sample_id WHERE s.scan_id = ? ORDER BY s.probe_order, s.id, c.id");
    st.bind(1, static_cast<int64_t>(scan_id));
    std::vector<ScanCurveReading> out;
    while (st.step()) {
      ScanCurveReading r;
      r.sample_id = st.column(0).int64();
      r.ix = st.column(1).int32();
      r.iy = st.column(2).int32();
      r.x_mm = column_real(st, "x_mm");
      r.y_mm = column_real(st, "y_mm");
      r.contact_z_mm = column_real(st, "contact_z_mm");
      r.reading = read_curve_reading(st, 6);
      out.push_back(r);
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), fmt::format("reading the curves of scan {}", scan_id));
  }
}

}  // namespace palp::storage

// Force-indentation curves: each probe's readings, stored with its sample (insert_sample).

#include <SQLiteCpp/Statement.h>
#include <fmt/format.h>

#include "palp/storage/repository.hpp"
#include "sql_values.hpp"
#include "sqlite_errors.hpp"

namespace palp::storage {
using detail::column_real;

namespace {

CurveReadingRecord read_curve_reading(const SQLite::Statement& st, int first) {
  CurveReadingRecord r;
  r.time_s = st.getColumn(first).getDouble();
  r.stage_z_mm = st.getColumn(first + 1).getDouble();
  for (int i = 0; i < 3; ++i) r.tau_g[static_cast<std::size_t>(i)] = st.getColumn(first + 2 + i).getDouble();
  r.normal_force_n = st.getColumn(first + 5).getDouble();
  return r;
}

}  // namespace

std::vector<CurveReadingRecord> Repository::list_curve(std::int64_t sample_id) {
  try {
    SQLite::Statement st(
        db_.sql(),
        "SELECT time_s, stage_z_mm, tau_1_g, tau_2_g, tau_3_g, normal_force_n FROM curve_readings "
        "WHERE sample_id = ? ORDER BY id");
    st.bind(1, static_cast<int64_t>(sample_id));
    std::vector<CurveReadingRecord> out;
    while (st.executeStep()) out.push_back(read_curve_reading(st, 0));
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), fmt::format("reading the curve of sample {}", sample_id));
  }
}

std::vector<ScanCurveReading> Repository::list_scan_curves(std::int64_t scan_id) {
  try {
    SQLite::Statement st(db_.sql(),
                         "SELECT s.id, s.ix, s.iy, s.x_mm AS x_mm, s.y_mm AS y_mm, s.contact_z_mm AS "
                         "contact_z_mm, c.time_s, c.stage_z_mm, c.tau_1_g, "
                         "c.tau_2_g, c.tau_3_g, c.normal_force_n FROM curve_readings c JOIN samples s ON "
                         "s.id = c.sample_id WHERE s.scan_id = ? ORDER BY s.probe_order, s.id, c.id");
    st.bind(1, static_cast<int64_t>(scan_id));
    std::vector<ScanCurveReading> out;
    while (st.executeStep()) {
      ScanCurveReading r;
      r.sample_id = st.getColumn(0).getInt64();
      r.ix = st.getColumn(1).getInt();
      r.iy = st.getColumn(2).getInt();
      r.x_mm = column_real(st, "x_mm");
      r.y_mm = column_real(st, "y_mm");
      r.contact_z_mm = column_real(st, "contact_z_mm");
      r.reading = read_curve_reading(st, 6);
      out.push_back(r);
    }
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), fmt::format("reading the curves of scan {}", scan_id));
  }
}

}  // namespace palp::storage

#pragma once
// Scans for the push's tests and benchmarks, stored through the repositories as a scan stores
// them (a raster scan's samples with their curves, a continuous scan's contacts, lines and
// readings, events, a map with its peaks, the calibrations a scan names), with values that differ
// from row to row; and the comparison of a scan in two databases, every field of every row read
// back through the repositories, ids aside (a scan's calibrations compared by their content).

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"

namespace palp::testing {

// A value that differs from row to row and is not a round decimal (it tests exact copying).
inline double varied(std::int64_t i, double scale) {
  return scale * (std::sin(0.37 * static_cast<double>(i)) + 1.0 / 3.0);
}

inline std::int64_t store_calibration(storage::Database& db, storage::CalibrationKind kind,
                                      const std::string& rig) {
  storage::CalibrationRepository calibrations(db);
  storage::NewCalibration c;
  c.kind = kind;
  c.operator_name = "ana";
  c.software_version = "0.1.0";
  c.rig = rig;
  c.values_json = R"({"kappa": 0.9731, "theta_c_deg": 1.25})";
  c.quality_json = R"({"rms_g": 0.0123})";
  c.measurements_json = R"({"points": [1, 2, 3]})";
  return calibrations.insert(c);
}

inline storage::NewScan new_scan(const std::string& rig, const std::string& strategy, std::int64_t planned) {
  storage::NewScan s;
  s.rig = rig;
  s.operator_name = "ana";
  s.sample_name = "phantom 7";
  s.notes = "pushed";
  s.strategy = strategy;
  s.config_text = "[scan]\nrig = \"" + rig + "\"\n# " + strategy + "\n";
  s.software_version = "0.1.0";
  s.planned_points = planned;
  return s;
}

inline storage::SampleRecord sample_at(std::int64_t scan_id, int ix, int iy, std::int64_t order) {
  storage::SampleRecord s;
  s.scan_id = scan_id;
  s.ix = ix;
  s.iy = iy;
  s.x_mm = 0.5 * ix + 1.0 / 7.0;
  s.y_mm = 0.5 * iy - 1.0 / 9.0;
  s.contact_z_mm = -10.0 + varied(order, 0.01);
  s.contact_sigma_mm = 0.002 + varied(order, 0.0001);
  s.depth_mm = 1.0;
  for (std::size_t k = 0; k < 3; ++k) {
    s.tau_before_g[k] = varied(order + static_cast<std::int64_t>(k), 3.0);
    s.tau_contact_g[k] = varied(order + 7 + static_cast<std::int64_t>(k), 30.0);
    s.force_n[k] = varied(order + 11 + static_cast<std::int64_t>(k), 0.2);
  }
  s.theta_l_rad = 0.1;
  s.delta_rad = varied(order, 1.0);
  s.normal_force_n = varied(order, 0.3);
  s.stiffness_n_per_mm = varied(order, 0.3);
  s.modulus_kpa = order % 5 == 0 ? storage::kMissing : varied(order, 80.0);  // some NULLs too
  s.baseline_n = varied(order, 0.001);
  s.fit_rms_n = varied(order, 0.0005);
  s.residual = varied(order, 0.01);
  s.flags = static_cast<std::uint32_t>(order % 3 == 0 ? storage::sample_flags::kHighResidual : 0);
  s.probe_order = order;
  s.started_s = 1.5 * static_cast<double>(order);
  s.finished_s = 1.5 * static_cast<double>(order) + 1.25;
  return s;
}

inline std::vector<storage::CurveReadingRecord> curve_of(std::int64_t order, int readings) {
  std::vector<storage::CurveReadingRecord> curve;
  for (int k = 0; k < readings; ++k) {
    storage::CurveReadingRecord r;
    r.time_s = 1.5 * static_cast<double>(order) + 0.01 * k;
    r.stage_z_mm = -9.0 - 0.0125 * k;
    r.tau_g = {varied(k, 1.0), varied(k + 1, 2.0), varied(k + 2, 3.0)};
    r.normal_force_n = varied(order * 100 + k, 0.4);
    curve.push_back(r);
  }
  return curve;
}

// Grid points (ix, iy) of a `columns` wide raster in probe order, from `first` to `last` - 1.
inline void store_raster_samples(storage::Repository& repo, std::int64_t scan_id, int columns,
                                 std::int64_t first, std::int64_t last, int curve_readings) {
  for (std::int64_t order = first; order < last; ++order) {
    const int ix = static_cast<int>(order % columns);
    const int iy = static_cast<int>(order / columns);
    repo.insert_sample(sample_at(scan_id, ix, iy, order), curve_of(order, curve_readings));
  }
}

// A raster scan of `points` samples (`columns` wide) with curves, events and a map; status
// `status`, or running when `points` is below `planned`.
inline std::int64_t store_raster_scan(storage::Database& db, const std::string& rig, int columns,
                                      std::int64_t points, int curve_readings, storage::ScanStatus status) {
  storage::Repository repo(db);
  storage::NewScan n = new_scan(rig, "raster", points);
  n.kinematics_calibration_id = store_calibration(db, storage::CalibrationKind::kKinematics, rig);
  n.loadcells_calibration_id = store_calibration(db, storage::CalibrationKind::kLoadCells, rig);
  const std::int64_t id = repo.create_scan(n);
  repo.log_event(id, storage::EventLevel::kInfo, "start", "scan started");
  repo.log_event(id, storage::EventLevel::kInfo, "tare", "tared");
  repo.log_event(id, storage::EventLevel::kInfo, "tare", "tared");  // the same event twice
  store_raster_samples(repo, id, columns, 0, points, curve_readings);
  if (status != storage::ScanStatus::kRunning) {
    repo.log_event(id, storage::EventLevel::kWarning, "end", "scan ended");
    repo.set_status(id, status);
    storage::MapRecord map;
    map.scan_id = id;
    map.resolution_mm = 0.1;
    map.image_path = "/maps/" + rig + ".png";
    map.grid_csv_path = "/maps/" + rig + ".csv";
    std::vector<storage::PeakRecord> peaks;
    for (int rank = 1; rank <= 3; ++rank) {
      storage::PeakRecord p;
      p.rank = rank;
      p.x_mm = varied(rank, 10.0);
      p.y_mm = varied(rank + 1, 10.0);
      p.stiffness_n_per_mm = varied(rank, 0.5);
      p.prominence_n_per_mm = varied(rank, 0.1);
      p.area_mm2 = varied(rank, 4.0);
      p.diameter_mm = varied(rank, 2.0);
      peaks.push_back(p);
    }
    repo.store_map(map, peaks);
  }
  return id;
}

inline std::vector<storage::ReadingRecord> line_readings(int line, int readings) {
  std::vector<storage::ReadingRecord> out;
  for (int k = 0; k < readings; ++k) {
    const std::int64_t i = static_cast<std::int64_t>(line) * 1000 + k;
    storage::ReadingRecord r;
    r.time_s = 0.01 * static_cast<double>(i);
    r.x_mm = 0.5 * line;
    r.y_mm = 0.05 * k + 1.0 / 3.0;
    r.stage_x_mm = r.x_mm + 40.0;
    r.stage_y_mm = r.y_mm + 30.0;
    r.stage_z_mm = -10.0 + varied(i, 0.01);
    for (std::size_t a = 0; a < 3; ++a) {
      r.tau_g[a] = varied(i + static_cast<std::int64_t>(a), 20.0);
      r.force_n[a] = varied(i + 5 + static_cast<std::int64_t>(a), 0.2);
    }
    r.normal_force_n = varied(i, 0.3);
    r.friction_force_n = varied(i + 3, 0.05);
    r.residual = varied(i, 0.001);
    r.flags = static_cast<std::uint32_t>(k % 50 == 0 ? storage::sample_flags::kFeedHold : 0);
    out.push_back(r);
  }
  return out;
}

inline void store_lines(storage::Repository& repo, std::int64_t scan_id, int first, int last, int readings) {
  for (int line = first; line < last; ++line) {
    storage::LineRecord l;
    l.scan_id = scan_id;
    l.line_index = line;
    l.axis = "y";
    l.segments = 3;
    l.started_s = 10.0 * line;
    l.finished_s = 10.0 * line + 9.5;
    repo.insert_line(l, line_readings(line, readings));
  }
}

// A continuous scan of `lines` lines of `readings` readings each, after its registration's
// lattice contacts (one without contact).
inline std::int64_t store_continuous_scan(storage::Database& db, const std::string& rig, int lines,
                                          int readings, storage::ScanStatus status) {
  storage::Repository repo(db);
  storage::NewScan n = new_scan(rig, "continuous", lines);
  n.registration_calibration_id = store_calibration(db, storage::CalibrationKind::kRegistration, rig);
  const std::int64_t id = repo.create_scan(n);
  repo.log_event(id, storage::EventLevel::kInfo, "start", "continuous scan started");
  for (int k = 0; k < 9; ++k) {
    storage::SurfaceContactRecord c;
    c.point_order = k;
    c.ix = k % 3;
    c.iy = k / 3;
    c.x_mm = 5.0 * c.ix + 0.125;
    c.y_mm = 5.0 * c.iy - 0.25;
    c.stage_x_mm = c.x_mm + 40.0;
    c.stage_y_mm = c.y_mm + 30.0;
    c.contact_z_mm = k == 4 ? storage::kMissing : -10.0 + varied(k, 0.02);
    c.contact_sigma_mm = k == 4 ? storage::kMissing : 0.003;
    repo.insert_surface_contact(id, c);
  }
  store_lines(repo, id, 0, lines, readings);
  if (status != storage::ScanStatus::kRunning) repo.set_status(id, status);
  return id;
}

// Doubles as stored: NaN (NULL) equals NaN, anything else must be the same double.
inline void expect_same_double(double a, double b, const std::string& what) {
  if (std::isnan(a) && std::isnan(b)) return;
  EXPECT_EQ(a, b) << what;
}

inline void expect_same_calibration(storage::Database& a, const std::optional<std::int64_t>& ia,
                                    storage::Database& b, const std::optional<std::int64_t>& ib,
                                    const std::string& what) {
  ASSERT_EQ(ia.has_value(), ib.has_value()) << what;
  if (!ia) return;
  storage::CalibrationRepository ca(a);
  storage::CalibrationRepository cb(b);
  const auto ra = ca.get(*ia);
  const auto rb = cb.get(*ib);
  ASSERT_TRUE(ra && rb) << what;
  EXPECT_EQ(ra->kind, rb->kind) << what;
  EXPECT_EQ(ra->created_at, rb->created_at) << what;
  EXPECT_EQ(ra->operator_name, rb->operator_name) << what;
  EXPECT_EQ(ra->software_version, rb->software_version) << what;
  EXPECT_EQ(ra->rig, rb->rig) << what;
  EXPECT_EQ(ra->values_json, rb->values_json) << what;
  EXPECT_EQ(ra->quality_json, rb->quality_json) << what;
  EXPECT_EQ(ra->measurements_json, rb->measurements_json) << what;
}

inline void expect_same_sample(const storage::SampleRecord& a, const storage::SampleRecord& b) {
  const std::string at = "sample (" + std::to_string(a.ix) + ", " + std::to_string(a.iy) + ")";
  EXPECT_EQ(a.ix, b.ix) << at;
  EXPECT_EQ(a.iy, b.iy) << at;
  const double av[] = {a.x_mm,
                       a.y_mm,
                       a.stage_x_mm,
                       a.stage_y_mm,
                       a.contact_z_mm,
                       a.contact_sigma_mm,
                       a.depth_mm,
                       a.tau_before_g[0],
                       a.tau_before_g[1],
                       a.tau_before_g[2],
                       a.tau_contact_g[0],
                       a.tau_contact_g[1],
                       a.tau_contact_g[2],
                       a.theta_l_rad,
                       a.delta_rad,
                       a.force_n[0],
                       a.force_n[1],
                       a.force_n[2],
                       a.normal_force_n,
                       a.stiffness_n_per_mm,
                       a.modulus_kpa,
                       a.baseline_n,
                       a.fit_rms_n,
                       a.residual,
                       a.started_s,
                       a.finished_s};
  const double bv[] = {b.x_mm,
                       b.y_mm,
                       b.stage_x_mm,
                       b.stage_y_mm,
                       b.contact_z_mm,
                       b.contact_sigma_mm,
                       b.depth_mm,
                       b.tau_before_g[0],
                       b.tau_before_g[1],
                       b.tau_before_g[2],
                       b.tau_contact_g[0],
                       b.tau_contact_g[1],
                       b.tau_contact_g[2],
                       b.theta_l_rad,
                       b.delta_rad,
                       b.force_n[0],
                       b.force_n[1],
                       b.force_n[2],
                       b.normal_force_n,
                       b.stiffness_n_per_mm,
                       b.modulus_kpa,
                       b.baseline_n,
                       b.fit_rms_n,
                       b.residual,
                       b.started_s,
                       b.finished_s};
  for (std::size_t i = 0; i < std::size(av); ++i)
    expect_same_double(av[i], bv[i], at + " value " + std::to_string(i));
  EXPECT_EQ(a.contact_method, b.contact_method) << at;
  EXPECT_EQ(a.flags, b.flags) << at;
  EXPECT_EQ(a.probe_order, b.probe_order) << at;
  EXPECT_EQ(a.strategy, b.strategy) << at;
  EXPECT_EQ(a.recorded_at, b.recorded_at) << at;
}

inline void expect_same_reading(const storage::ReadingRecord& a, const storage::ReadingRecord& b,
                                const std::string& at) {
  EXPECT_EQ(a.line_index, b.line_index) << at;
  const double av[] = {a.time_s,     a.x_mm,       a.y_mm,           a.stage_x_mm,       a.stage_y_mm,
                       a.stage_z_mm, a.tau_g[0],   a.tau_g[1],       a.tau_g[2],         a.force_n[0],
                       a.force_n[1], a.force_n[2], a.normal_force_n, a.friction_force_n, a.residual};
  const double bv[] = {b.time_s,     b.x_mm,       b.y_mm,           b.stage_x_mm,       b.stage_y_mm,
                       b.stage_z_mm, b.tau_g[0],   b.tau_g[1],       b.tau_g[2],         b.force_n[0],
                       b.force_n[1], b.force_n[2], b.normal_force_n, b.friction_force_n, b.residual};
  for (std::size_t i = 0; i < std::size(av); ++i)
    expect_same_double(av[i], bv[i], at + " value " + std::to_string(i));
  EXPECT_EQ(a.flags, b.flags) << at;
}

// Scan `ia` of `a` and scan `ib` of `b` hold the same rows, field for field.
inline void expect_same_scan(storage::Database& a, std::int64_t ia, storage::Database& b, std::int64_t ib) {
  storage::Repository ra(a);
  storage::Repository rb(b);
  const auto sa = ra.get_scan(ia);
  const auto sb = rb.get_scan(ib);
  ASSERT_TRUE(sa && sb);
  const std::string at = "scan " + sa->uuid;
  EXPECT_EQ(sa->uuid, sb->uuid) << at;
  EXPECT_EQ(sa->started_at, sb->started_at) << at;
  EXPECT_EQ(sa->finished_at, sb->finished_at) << at;
  EXPECT_EQ(sa->status, sb->status) << at;
  EXPECT_EQ(sa->rig, sb->rig) << at;
  EXPECT_EQ(sa->operator_name, sb->operator_name) << at;
  EXPECT_EQ(sa->sample_name, sb->sample_name) << at;
  EXPECT_EQ(sa->notes, sb->notes) << at;
  EXPECT_EQ(sa->strategy, sb->strategy) << at;
  EXPECT_EQ(sa->config_text, sb->config_text) << at;
  EXPECT_EQ(sa->config_hash, sb->config_hash) << at;
  EXPECT_EQ(sa->software_version, sb->software_version) << at;
  EXPECT_EQ(sa->planned_points, sb->planned_points) << at;
  expect_same_calibration(a, sa->kinematics_calibration_id, b, sb->kinematics_calibration_id,
                          at + " kinematics");
  expect_same_calibration(a, sa->loadcells_calibration_id, b, sb->loadcells_calibration_id,
                          at + " loadcells");
  expect_same_calibration(a, sa->registration_calibration_id, b, sb->registration_calibration_id,
                          at + " registration");

  const auto samples_a = ra.list_samples(ia);
  const auto samples_b = rb.list_samples(ib);
  ASSERT_EQ(samples_a.size(), samples_b.size()) << at;
  for (std::size_t i = 0; i < samples_a.size(); ++i) {
    expect_same_sample(samples_a[i], samples_b[i]);
    const auto ca = ra.list_curve(samples_a[i].id);
    const auto cb = rb.list_curve(samples_b[i].id);
    ASSERT_EQ(ca.size(), cb.size()) << at << " curve of sample " << i;
    for (std::size_t k = 0; k < ca.size(); ++k) {
      const std::string rd = at + " curve reading " + std::to_string(k) + " of sample " + std::to_string(i);
      expect_same_double(ca[k].time_s, cb[k].time_s, rd);
      expect_same_double(ca[k].stage_z_mm, cb[k].stage_z_mm, rd);
      for (std::size_t t = 0; t < 3; ++t) expect_same_double(ca[k].tau_g[t], cb[k].tau_g[t], rd);
      expect_same_double(ca[k].normal_force_n, cb[k].normal_force_n, rd);
    }
  }

  const auto contacts_a = ra.list_surface_contacts(ia);
  const auto contacts_b = rb.list_surface_contacts(ib);
  ASSERT_EQ(contacts_a.size(), contacts_b.size()) << at;
  for (std::size_t i = 0; i < contacts_a.size(); ++i) {
    const auto& x = contacts_a[i];
    const auto& y = contacts_b[i];
    const std::string c = at + " contact " + std::to_string(i);
    EXPECT_EQ(x.point_order, y.point_order) << c;
    EXPECT_EQ(x.ix, y.ix) << c;
    EXPECT_EQ(x.iy, y.iy) << c;
    for (auto [p, q] : {std::pair{x.x_mm, y.x_mm},
                        {x.y_mm, y.y_mm},
                        {x.stage_x_mm, y.stage_x_mm},
                        {x.stage_y_mm, y.stage_y_mm},
                        {x.contact_z_mm, y.contact_z_mm},
                        {x.contact_sigma_mm, y.contact_sigma_mm}})
      expect_same_double(p, q, c);
    EXPECT_EQ(x.recorded_at, y.recorded_at) << c;
  }

  const auto lines_a = ra.list_lines(ia);
  const auto lines_b = rb.list_lines(ib);
  ASSERT_EQ(lines_a.size(), lines_b.size()) << at;
  for (std::size_t i = 0; i < lines_a.size(); ++i) {
    const auto& x = lines_a[i];
    const auto& y = lines_b[i];
    const std::string l = at + " line " + std::to_string(x.line_index);
    EXPECT_EQ(x.line_index, y.line_index) << l;
    EXPECT_EQ(x.axis, y.axis) << l;
    EXPECT_EQ(x.segments, y.segments) << l;
    EXPECT_EQ(x.flags, y.flags) << l;
    expect_same_double(x.started_s, y.started_s, l);
    expect_same_double(x.finished_s, y.finished_s, l);
    EXPECT_EQ(x.recorded_at, y.recorded_at) << l;
    EXPECT_EQ(x.reading_count, y.reading_count) << l;
  }
  const auto readings_a = ra.list_readings(ia);
  const auto readings_b = rb.list_readings(ib);
  ASSERT_EQ(readings_a.size(), readings_b.size()) << at;
  for (std::size_t i = 0; i < readings_a.size(); ++i)
    expect_same_reading(readings_a[i], readings_b[i], at + " reading " + std::to_string(i));

  const auto events_a = ra.list_events(ia);
  const auto events_b = rb.list_events(ib);
  ASSERT_EQ(events_a.size(), events_b.size()) << at;
  for (std::size_t i = 0; i < events_a.size(); ++i) {
    EXPECT_EQ(events_a[i].time, events_b[i].time) << at << " event " << i;
    EXPECT_EQ(events_a[i].level, events_b[i].level) << at << " event " << i;
    EXPECT_EQ(events_a[i].kind, events_b[i].kind) << at << " event " << i;
    EXPECT_EQ(events_a[i].message, events_b[i].message) << at << " event " << i;
  }

  const auto maps_a = ra.list_maps(ia);
  const auto maps_b = rb.list_maps(ib);
  ASSERT_EQ(maps_a.size(), maps_b.size()) << at;
  for (std::size_t i = 0; i < maps_a.size(); ++i) {
    const std::string m = at + " map " + std::to_string(i);
    EXPECT_EQ(maps_a[i].kind, maps_b[i].kind) << m;
    EXPECT_EQ(maps_a[i].resolution_mm, maps_b[i].resolution_mm) << m;
    EXPECT_EQ(maps_a[i].image_path, maps_b[i].image_path) << m;
    EXPECT_EQ(maps_a[i].grid_csv_path, maps_b[i].grid_csv_path) << m;
    EXPECT_EQ(maps_a[i].grid_raw_path, maps_b[i].grid_raw_path) << m;
    EXPECT_EQ(maps_a[i].created_at, maps_b[i].created_at) << m;
    const auto pa = ra.list_peaks(maps_a[i].id);
    const auto pb = rb.list_peaks(maps_b[i].id);
    ASSERT_EQ(pa.size(), pb.size()) << m;
    for (std::size_t k = 0; k < pa.size(); ++k) {
      EXPECT_EQ(pa[k].rank, pb[k].rank) << m;
      for (auto [p, q] : {std::pair{pa[k].x_mm, pb[k].x_mm},
                          {pa[k].y_mm, pb[k].y_mm},
                          {pa[k].stiffness_n_per_mm, pb[k].stiffness_n_per_mm},
                          {pa[k].prominence_n_per_mm, pb[k].prominence_n_per_mm},
                          {pa[k].area_mm2, pb[k].area_mm2},
                          {pa[k].diameter_mm, pb[k].diameter_mm}})
        expect_same_double(p, q, m + " peak");
    }
  }
}

// Every scan of `a` is in `b`, the same row for row (looked up by uuid).
inline void expect_all_scans_copied(storage::Database& a, storage::Database& b) {
  storage::Repository ra(a);
  storage::Repository rb(b);
  const auto scans = ra.list_scans();
  EXPECT_EQ(scans.size(), rb.list_scans().size());
  for (const auto& l : scans) {
    const auto there = rb.find_scan_by_uuid(l.scan.uuid);
    ASSERT_TRUE(there) << "scan " << l.scan.uuid << " was not pushed";
    expect_same_scan(a, l.scan.id, b, there->id);
  }
}

}  // namespace palp::testing

#include "palp/storage/repository.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "palp/storage/hash.hpp"
#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/error.hpp"
#include "palp/storage/storage_error.hpp"
#include "push_rows.hpp"
#include "refusal_codes.hpp"
#include "sql_values.hpp"

namespace palp::storage {

namespace {

using detail::bind_real;
using detail::column_real;
using detail::column_text;

constexpr const char* kScanColumns =
    "id, uuid, started_at, finished_at, status, rig, operator, sample, notes, strategy, config_text, "
    "config_hash, software_version, planned_points, kinematics_calibration_id, loadcells_calibration_id, "
    "registration_calibration_id";

std::optional<std::int64_t> column_id(const sql::Statement& st, const char* name) {
  const sql::Column c = st.column(name);
  if (c.is_null()) return std::nullopt;
  return c.int64();
}

void bind_id(sql::Statement& st, const char* name, const std::optional<std::int64_t>& id) {
  if (id) {
    st.bind(name, static_cast<int64_t>(*id));
  } else {
    st.bind_null(name);
  }
}

ScanRecord read_scan(const sql::Statement& st) {
  ScanRecord r;
  r.id = st.column("id").int64();
  r.uuid = column_text(st, "uuid");
  r.started_at = column_text(st, "started_at");
  r.finished_at = column_text(st, "finished_at");
  r.status = scan_status_from_string(column_text(st, "status"));
  r.rig = column_text(st, "rig");
  r.operator_name = column_text(st, "operator");
  r.sample_name = column_text(st, "sample");
  r.notes = column_text(st, "notes");
  r.strategy = column_text(st, "strategy");
  r.config_text = column_text(st, "config_text");
  r.config_hash = column_text(st, "config_hash");
  r.software_version = column_text(st, "software_version");
  r.planned_points = st.column("planned_points").int64();
  r.kinematics_calibration_id = column_id(st, "kinematics_calibration_id");
  r.loadcells_calibration_id = column_id(st, "loadcells_calibration_id");
  r.registration_calibration_id = column_id(st, "registration_calibration_id");
  return r;
}

constexpr const char* kSampleColumns =
    "id, scan_id, ix, iy, x_mm, y_mm, stage_x_mm, stage_y_mm, contact_z_mm, depth_mm, tau_before_1_g, "
    "tau_before_2_g, "
    "tau_before_3_g, tau_contact_1_g, tau_contact_2_g, tau_contact_3_g, theta_l_rad, delta_rad, "
    "force_x_n, force_y_n, force_z_n, normal_force_n, stiffness_n_per_mm, residual, flags, "
    "probe_order, strategy, started_s, finished_s, recorded_at, contact_method, contact_sigma_mm, "
    "modulus_kpa, "
    "baseline_n, fit_rms_n, surface_z_mm, surface_sigma_mm";

// The per-axis columns of a sample, as named in the samples table and as its parameters.
constexpr std::array<const char*, 3> kTauBeforeColumns = {"tau_before_1_g", "tau_before_2_g",
                                                          "tau_before_3_g"};
constexpr std::array<const char*, 3> kTauContactColumns = {"tau_contact_1_g", "tau_contact_2_g",
                                                           "tau_contact_3_g"};
constexpr std::array<const char*, 3> kForceColumns = {"force_x_n", "force_y_n", "force_z_n"};
constexpr std::array<const char*, 3> kTauBeforeParameters = {":tau_before_1_g", ":tau_before_2_g",
                                                             ":tau_before_3_g"};
constexpr std::array<const char*, 3> kTauContactParameters = {":tau_contact_1_g", ":tau_contact_2_g",
                                                              ":tau_contact_3_g"};
constexpr std::array<const char*, 3> kForceParameters = {":force_x_n", ":force_y_n", ":force_z_n"};

SampleRecord read_sample(const sql::Statement& st) {
  SampleRecord s;
  s.id = st.column("id").int64();
  s.scan_id = st.column("scan_id").int64();
  s.ix = st.column("ix").int32();
  s.iy = st.column("iy").int32();
  s.x_mm = column_real(st, "x_mm");
  s.y_mm = column_real(st, "y_mm");
  s.stage_x_mm = column_real(st, "stage_x_mm");
  s.stage_y_mm = column_real(st, "stage_y_mm");
  s.contact_z_mm = column_real(st, "contact_z_mm");
  s.depth_mm = column_real(st, "depth_mm");
  for (std::size_t i = 0; i < 3; ++i) {
    s.tau_before_g[i] = column_real(st, kTauBeforeColumns[i]);
    s.tau_contact_g[i] = column_real(st, kTauContactColumns[i]);
  }
  s.theta_l_rad = column_real(st, "theta_l_rad");
  s.delta_rad = column_real(st, "delta_rad");
  for (std::size_t i = 0; i < 3; ++i) s.force_n[i] = column_real(st, kForceColumns[i]);
  s.normal_force_n = column_real(st, "normal_force_n");
  s.stiffness_n_per_mm = column_real(st, "stiffness_n_per_mm");
  s.residual = column_real(st, "residual");
  s.flags = static_cast<std::uint32_t>(st.column("flags").int64());
  s.probe_order = st.column("probe_order").int64();
  s.strategy = column_text(st, "strategy");
  s.started_s = column_real(st, "started_s");
  s.finished_s = column_real(st, "finished_s");
  s.recorded_at = column_text(st, "recorded_at");
  s.contact_method = st.column("contact_method").is_null() ? "threshold" : column_text(st, "contact_method");
  s.contact_sigma_mm = column_real(st, "contact_sigma_mm");
  s.modulus_kpa = column_real(st, "modulus_kpa");
  s.baseline_n = column_real(st, "baseline_n");
  s.fit_rms_n = column_real(st, "fit_rms_n");
  s.surface_z_mm = column_real(st, "surface_z_mm");
  s.surface_sigma_mm = column_real(st, "surface_sigma_mm");
  return s;
}

}  // namespace

std::string utc_now_iso8601() {
  using namespace std::chrono;
  const auto now = system_clock::now();
  const std::time_t t = system_clock::to_time_t(now);
  const auto ms = duration_cast<milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", tm.tm_year + 1900, tm.tm_mon + 1,
                     tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
}

std::string random_uuid_v4() {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  std::uint64_t hi = rng();
  std::uint64_t lo = rng();
  hi = (hi & 0xFFFFFFFFFFFF0FFFULL) | 0x0000000000004000ULL;  // version 4
  lo = (lo & 0x3FFFFFFFFFFFFFFFULL) | 0x8000000000000000ULL;  // RFC 4122 variant
  return fmt::format("{:08x}-{:04x}-{:04x}-{:04x}-{:012x}", hi >> 32, (hi >> 16) & 0xFFFF, hi & 0xFFFF,
                     lo >> 48, lo & 0xFFFFFFFFFFFFULL);
}

Repository::Repository(Database& db) : db_(db) {}

std::int64_t Repository::create_scan(const NewScan& scan) {
  try {
    sql::Statement st = db_.prepare(
        "INSERT INTO scans (uuid, started_at, status, rig, operator, sample, notes, strategy, "
        "config_text, config_hash, software_version, planned_points, kinematics_calibration_id, "
        "loadcells_calibration_id, registration_calibration_id) "
        "VALUES (:uuid, :started_at, 'running', :rig, :operator, :sample, :notes, :strategy, "
        ":config_text, :config_hash, :software_version, :planned_points, "
        ":kinematics_calibration_id, :loadcells_calibration_id, :registration_calibration_id) RETURNING id");
    st.bind(":uuid", random_uuid_v4());
    st.bind(":started_at", utc_now_iso8601());
    st.bind(":rig", scan.rig);
    st.bind(":operator", scan.operator_name);
    st.bind(":sample", scan.sample_name);
    st.bind(":notes", scan.notes);
    st.bind(":strategy", scan.strategy);
    st.bind(":config_text", scan.config_text);
    st.bind(":config_hash", config_hash(scan.config_text));
    st.bind(":software_version", scan.software_version);
    st.bind(":planned_points", static_cast<int64_t>(scan.planned_points));
    bind_id(st, ":kinematics_calibration_id", scan.kinematics_calibration_id);
    bind_id(st, ":loadcells_calibration_id", scan.loadcells_calibration_id);
    bind_id(st, ":registration_calibration_id", scan.registration_calibration_id);
    return st.insert_id();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "creating a scan");
  }
}

void Repository::set_status(std::int64_t scan_id, ScanStatus status) {
  try {
    sql::Statement st =
        db_.prepare("UPDATE scans SET status = :status, finished_at = :finished_at WHERE id = :scan_id");
    st.bind(":status", to_string(status));
    if (status == ScanStatus::kRunning) {
      st.bind_null(":finished_at");
    } else {
      st.bind(":finished_at", utc_now_iso8601());
    }
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    if (st.exec() == 0) {
      throw StorageError(StorageError::Kind::kNoSuchRecord, db_.name(), detail::kSqliteOk, detail::kSqliteOk,
                         fmt::format("{}: no scan with id {}", db_.name(), scan_id));
    }
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "setting a scan's status");
  }
}

std::optional<ScanRecord> Repository::get_scan(std::int64_t scan_id) {
  try {
    sql::Statement st = db_.prepare(fmt::format("SELECT {} FROM scans WHERE id = :scan_id", kScanColumns));
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    if (!st.step()) return std::nullopt;
    return read_scan(st);
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "reading a scan");
  }
}

std::optional<ScanRecord> Repository::find_scan_by_uuid(const std::string& uuid) {
  try {
    sql::Statement st = db_.prepare(fmt::format("SELECT {} FROM scans WHERE uuid = :uuid", kScanColumns));
    st.bind(":uuid", uuid);
    if (!st.step()) return std::nullopt;
    return read_scan(st);
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "reading a scan");
  }
}

std::vector<ScanListing> Repository::list_scans(const std::optional<std::string>& rig) {
  try {
    sql::Statement st =
        db_.prepare(fmt::format("SELECT {}, (SELECT count(*) FROM samples WHERE samples.scan_id = "
                                "scans.id) AS sample_count, (SELECT count(*) FROM readings JOIN "
                                "scan_lines ON readings.line_id = scan_lines.id WHERE "
                                "scan_lines.scan_id = scans.id) AS reading_count FROM scans "
                                "{}ORDER BY id DESC",
                                kScanColumns, rig ? "WHERE rig = :rig " : ""));
    if (rig) st.bind(":rig", *rig);
    std::vector<ScanListing> out;
    while (st.step()) {
      out.push_back({read_scan(st), st.column("sample_count").int64(), st.column("reading_count").int64()});
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing scans");
  }
}

std::int64_t Repository::insert_sample(const SampleRecord& s, const std::vector<CurveReadingRecord>& curve) {
  try {
    // One transaction for the sample and its curve: durable (WAL) when it returns, before the
    // next probe starts, and never a sample without its curve.
    sql::Transaction txn(db_.connection());
    sql::StatementLoan sample_insert = db_.cached(
        "INSERT INTO samples (scan_id, ix, iy, x_mm, y_mm, stage_x_mm, stage_y_mm, contact_z_mm, depth_mm, "
        "tau_before_1_g, "
        "tau_before_2_g, tau_before_3_g, tau_contact_1_g, tau_contact_2_g, tau_contact_3_g, "
        "theta_l_rad, delta_rad, force_x_n, force_y_n, force_z_n, normal_force_n, "
        "stiffness_n_per_mm, residual, flags, probe_order, strategy, started_s, finished_s, "
        "recorded_at, contact_method, contact_sigma_mm, modulus_kpa, baseline_n, fit_rms_n, surface_z_mm, "
        "surface_sigma_mm) VALUES "
        "(:scan_id, "
        ":ix, :iy, :x_mm, :y_mm, :stage_x_mm, :stage_y_mm, :contact_z_mm, "
        ":depth_mm, "
        ":tau_before_1_g, :tau_before_2_g, :tau_before_3_g, :tau_contact_1_g, :tau_contact_2_g, "
        ":tau_contact_3_g, :theta_l_rad, :delta_rad, :force_x_n, :force_y_n, :force_z_n, "
        ":normal_force_n, :stiffness_n_per_mm, :residual, :flags, :probe_order, :strategy, "
        ":started_s, :finished_s, :recorded_at, :contact_method, :contact_sigma_mm, :modulus_kpa, "
        ":baseline_n, "
        ":fit_rms_n, :surface_z_mm, :surface_sigma_mm) RETURNING id");
    sql::Statement& st = *sample_insert;
    st.bind(":scan_id", static_cast<int64_t>(s.scan_id));
    st.bind(":ix", s.ix);
    st.bind(":iy", s.iy);
    bind_real(st, ":x_mm", s.x_mm);
    bind_real(st, ":y_mm", s.y_mm);
    bind_real(st, ":stage_x_mm", s.stage_x_mm);
    bind_real(st, ":stage_y_mm", s.stage_y_mm);
    bind_real(st, ":contact_z_mm", s.contact_z_mm);
    bind_real(st, ":depth_mm", s.depth_mm);
    for (std::size_t i = 0; i < 3; ++i) {
      bind_real(st, kTauBeforeParameters[i], s.tau_before_g[i]);
      bind_real(st, kTauContactParameters[i], s.tau_contact_g[i]);
    }
    bind_real(st, ":theta_l_rad", s.theta_l_rad);
    bind_real(st, ":delta_rad", s.delta_rad);
    for (std::size_t i = 0; i < 3; ++i) bind_real(st, kForceParameters[i], s.force_n[i]);
    bind_real(st, ":normal_force_n", s.normal_force_n);
    bind_real(st, ":stiffness_n_per_mm", s.stiffness_n_per_mm);
    bind_real(st, ":residual", s.residual);
    st.bind(":flags", static_cast<int64_t>(s.flags));
    st.bind(":probe_order", static_cast<int64_t>(s.probe_order));
    st.bind(":strategy", s.strategy);
    bind_real(st, ":started_s", s.started_s);
    bind_real(st, ":finished_s", s.finished_s);
    st.bind(":recorded_at", s.recorded_at.empty() ? utc_now_iso8601() : s.recorded_at);
    if (s.contact_method != "fit" && s.contact_method != "threshold")
      throw std::invalid_argument(
          fmt::format("sample: contact_method must be 'fit' or 'threshold', got '{}'", s.contact_method));
    st.bind(":contact_method", s.contact_method);
    bind_real(st, ":contact_sigma_mm", s.contact_sigma_mm);
    bind_real(st, ":modulus_kpa", s.modulus_kpa);
    bind_real(st, ":baseline_n", s.baseline_n);
    bind_real(st, ":fit_rms_n", s.fit_rms_n);
    bind_real(st, ":surface_z_mm", s.surface_z_mm);
    bind_real(st, ":surface_sigma_mm", s.surface_sigma_mm);
    const std::int64_t id = st.insert_id();
    // Many readings to a statement: a probe's 80-reading curve takes one round trip to a server.
    detail::RowBatch batch(db_, detail::curve_readings_table());
    for (const CurveReadingRecord& r : curve) {
      if (!std::isfinite(r.time_s) || !std::isfinite(r.stage_z_mm) || !std::isfinite(r.normal_force_n) ||
          !std::isfinite(r.tau_g[0]) || !std::isfinite(r.tau_g[1]) || !std::isfinite(r.tau_g[2]))
        throw std::invalid_argument(fmt::format(
            "sample ({}, {}): a curve reading is not finite (time_s {}, stage_z_mm {}, normal_force_n {})",
            s.ix, s.iy, r.time_s, r.stage_z_mm, r.normal_force_n));
      detail::Row row;
      row.values = {r.time_s, r.stage_z_mm, r.tau_g[0], r.tau_g[1], r.tau_g[2], r.normal_force_n};
      batch.add(id, row);
    }
    batch.flush();
    txn.commit();
    return id;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(),
                 fmt::format("storing the sample of scan {} at grid point ({}, {})", s.scan_id, s.ix, s.iy));
  }
}

void Repository::update_sample_readings(std::int64_t scan_id, const std::vector<SampleRecord>& samples) {
  try {
    sql::Transaction txn(db_.connection());
    sql::StatementLoan update = db_.cached(
        "UPDATE samples SET surface_z_mm = :surface_z_mm, surface_sigma_mm = :surface_sigma_mm, "
        "normal_force_n = :normal_force_n, stiffness_n_per_mm = :stiffness_n_per_mm, modulus_kpa = "
        ":modulus_kpa, "
        "baseline_n = :baseline_n, fit_rms_n = :fit_rms_n WHERE id = :id AND scan_id = :scan_id");
    sql::Statement& st = *update;
    for (const SampleRecord& s : samples) {
      for (const auto& [name, v] :
           {std::pair{"surface_z_mm", s.surface_z_mm}, std::pair{"surface_sigma_mm", s.surface_sigma_mm},
            std::pair{"normal_force_n", s.normal_force_n},
            std::pair{"stiffness_n_per_mm", s.stiffness_n_per_mm}, std::pair{"modulus_kpa", s.modulus_kpa},
            std::pair{"baseline_n", s.baseline_n}, std::pair{"fit_rms_n", s.fit_rms_n}})
        if (std::isinf(v))
          throw std::invalid_argument(
              fmt::format("sample {}: {} must be finite or missing, got {}", s.id, name, v));
      st.reset();
      st.bind(":id", static_cast<int64_t>(s.id));
      st.bind(":scan_id", static_cast<int64_t>(scan_id));
      bind_real(st, ":surface_z_mm", s.surface_z_mm);
      bind_real(st, ":surface_sigma_mm", s.surface_sigma_mm);
      bind_real(st, ":normal_force_n", s.normal_force_n);
      bind_real(st, ":stiffness_n_per_mm", s.stiffness_n_per_mm);
      bind_real(st, ":modulus_kpa", s.modulus_kpa);
      bind_real(st, ":baseline_n", s.baseline_n);
      bind_real(st, ":fit_rms_n", s.fit_rms_n);
      if (st.exec() != 1)
        throw StorageError(StorageError::Kind::kNoSuchRecord, db_.name(), detail::kSqliteOk,
                           detail::kSqliteOk,
                           fmt::format("{}: scan {} has no sample {}", db_.name(), scan_id, s.id));
    }
    txn.commit();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), fmt::format("updating the samples of scan {}", scan_id));
  }
}

std::vector<SampleRecord> Repository::list_samples(std::int64_t scan_id) {
  try {
    sql::Statement st =
        db_.prepare(fmt::format("SELECT {} FROM samples WHERE scan_id = :scan_id "
                                "ORDER BY probe_order, id",
                                kSampleColumns));
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    std::vector<SampleRecord> out;
    while (st.step()) out.push_back(read_sample(st));
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing samples");
  }
}

std::optional<std::string> Repository::first_contact_method(std::int64_t scan_id) {
  try {
    sql::Statement st =
        db_.prepare("SELECT contact_method FROM samples WHERE scan_id = ? ORDER BY probe_order, id LIMIT 1");
    st.bind(1, static_cast<int64_t>(scan_id));
    if (!st.step()) return std::nullopt;
    return st.column(0).text();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), fmt::format("reading how scan {} found its contacts", scan_id));
  }
}

std::int64_t Repository::count_samples(std::int64_t scan_id) {
  try {
    sql::Statement st = db_.prepare("SELECT count(*) AS sample_count FROM samples WHERE scan_id = :scan_id");
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    st.step();
    return st.column("sample_count").int64();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "counting samples");
  }
}

std::vector<GridIndex> Repository::completed_points(std::int64_t scan_id) {
  try {
    sql::Statement st = db_.prepare("SELECT ix, iy FROM samples WHERE scan_id = :scan_id ORDER BY ix, iy");
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    std::vector<GridIndex> out;
    while (st.step()) {
      out.push_back({st.column("ix").int32(), st.column("iy").int32()});
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing completed grid points");
  }
}

std::int64_t Repository::log_event(std::optional<std::int64_t> scan_id, EventLevel level,
                                   const std::string& kind, const std::string& message) {
  try {
    sql::Statement st = db_.prepare(
        "INSERT INTO events (scan_id, time, level, kind, message) "
        "VALUES (:scan_id, :time, :level, :kind, :message) RETURNING id");
    if (scan_id) {
      st.bind(":scan_id", static_cast<int64_t>(*scan_id));
    } else {
      st.bind_null(":scan_id");
    }
    st.bind(":time", utc_now_iso8601());
    st.bind(":level", to_string(level));
    st.bind(":kind", kind);
    st.bind(":message", message);
    return st.insert_id();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "logging an event");
  }
}

std::vector<EventRecord> Repository::list_events(std::int64_t scan_id) {
  try {
    sql::Statement st = db_.prepare(
        "SELECT id, scan_id, time, level, kind, message FROM events "
        "WHERE scan_id = :scan_id ORDER BY id");
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    std::vector<EventRecord> out;
    while (st.step()) {
      EventRecord e;
      e.id = st.column("id").int64();
      e.scan_id = st.column("scan_id").int64();
      e.time = column_text(st, "time");
      e.level = event_level_from_string(column_text(st, "level"));
      e.kind = column_text(st, "kind");
      e.message = column_text(st, "message");
      out.push_back(std::move(e));
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing events");
  }
}

std::int64_t Repository::store_map(const MapRecord& map, const std::vector<PeakRecord>& peaks) {
  try {
    sql::Transaction txn(db_.connection());
    sql::Statement st = db_.prepare(
        "INSERT INTO maps (scan_id, kind, resolution_mm, image_path, grid_csv_path, "
        "grid_raw_path, created_at) VALUES (:scan_id, :kind, :resolution_mm, :image_path, "
        ":grid_csv_path, :grid_raw_path, :created_at) RETURNING id");
    st.bind(":scan_id", static_cast<int64_t>(map.scan_id));
    st.bind(":kind", map.kind);
    st.bind(":resolution_mm", map.resolution_mm);
    st.bind(":image_path", map.image_path);
    st.bind(":grid_csv_path", map.grid_csv_path);
    st.bind(":grid_raw_path", map.grid_raw_path);
    st.bind(":created_at", utc_now_iso8601());
    const std::int64_t map_id = st.insert_id();
    sql::Statement pk = db_.prepare(
        "INSERT INTO peaks (map_id, rank, x_mm, y_mm, stiffness_n_per_mm, "
        "prominence_n_per_mm, area_mm2, diameter_mm) VALUES (:map_id, :rank, :x_mm, :y_mm, "
        ":stiffness_n_per_mm, :prominence_n_per_mm, :area_mm2, :diameter_mm)");
    for (const PeakRecord& p : peaks) {
      pk.reset();
      pk.bind(":map_id", static_cast<int64_t>(map_id));
      pk.bind(":rank", p.rank);
      pk.bind(":x_mm", p.x_mm);
      pk.bind(":y_mm", p.y_mm);
      pk.bind(":stiffness_n_per_mm", p.stiffness_n_per_mm);
      pk.bind(":prominence_n_per_mm", p.prominence_n_per_mm);
      pk.bind(":area_mm2", p.area_mm2);
      pk.bind(":diameter_mm", p.diameter_mm);
      pk.exec();
    }
    txn.commit();
    return map_id;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "storing a map");
  }
}

std::vector<MapRecord> Repository::list_maps(std::int64_t scan_id) {
  try {
    sql::Statement st = db_.prepare(
        "SELECT id, scan_id, kind, resolution_mm, image_path, grid_csv_path, "
        "grid_raw_path, created_at FROM maps WHERE scan_id = :scan_id ORDER BY id");
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    std::vector<MapRecord> out;
    while (st.step()) {
      MapRecord m;
      m.id = st.column("id").int64();
      m.scan_id = st.column("scan_id").int64();
      m.kind = column_text(st, "kind");
      m.resolution_mm = st.column("resolution_mm").real();
      m.image_path = column_text(st, "image_path");
      m.grid_csv_path = column_text(st, "grid_csv_path");
      m.grid_raw_path = column_text(st, "grid_raw_path");
      m.created_at = column_text(st, "created_at");
      out.push_back(std::move(m));
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing maps");
  }
}

std::vector<PeakRecord> Repository::list_peaks(std::int64_t map_id) {
  try {
    sql::Statement st = db_.prepare(
        "SELECT id, map_id, rank, x_mm, y_mm, stiffness_n_per_mm, prominence_n_per_mm, "
        "area_mm2, diameter_mm FROM peaks WHERE map_id = :map_id ORDER BY rank");
    st.bind(":map_id", static_cast<int64_t>(map_id));
    std::vector<PeakRecord> out;
    while (st.step()) {
      PeakRecord p;
      p.id = st.column("id").int64();
      p.map_id = st.column("map_id").int64();
      p.rank = st.column("rank").int32();
      p.x_mm = st.column("x_mm").real();
      p.y_mm = st.column("y_mm").real();
      p.stiffness_n_per_mm = st.column("stiffness_n_per_mm").real();
      p.prominence_n_per_mm = st.column("prominence_n_per_mm").real();
      p.area_mm2 = st.column("area_mm2").real();
      p.diameter_mm = st.column("diameter_mm").real();
      out.push_back(p);
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing peaks");
  }
}

}  // namespace palp::storage

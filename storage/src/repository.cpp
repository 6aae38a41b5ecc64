#include "palp/storage/repository.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <random>

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>
#include <fmt/format.h>

#include "palp/storage/hash.hpp"
#include "palp/storage/storage_error.hpp"
#include "sqlite_errors.hpp"

namespace palp::storage {

namespace {

// NaN means "no value" in memory and NULL in the table.
void bind_real(SQLite::Statement& st, int index, double value) {
  if (std::isnan(value)) {
    st.bind(index);
  } else {
    st.bind(index, value);
  }
}

double column_real(const SQLite::Statement& st, int index) {
  const SQLite::Column c = st.getColumn(index);
  return c.isNull() ? kMissing : c.getDouble();
}

std::string column_text(const SQLite::Statement& st, int index) {
  const SQLite::Column c = st.getColumn(index);
  return c.isNull() ? std::string() : c.getString();
}

constexpr const char* kScanColumns =
    "id, uuid, started_at, finished_at, status, operator, sample, notes, strategy, config_text, "
    "config_hash, software_version, planned_points";

ScanRecord read_scan(const SQLite::Statement& st) {
  ScanRecord r;
  r.id = st.getColumn(0).getInt64();
  r.uuid = column_text(st, 1);
  r.started_at = column_text(st, 2);
  r.finished_at = column_text(st, 3);
  r.status = scan_status_from_string(column_text(st, 4));
  r.operator_name = column_text(st, 5);
  r.sample_name = column_text(st, 6);
  r.notes = column_text(st, 7);
  r.strategy = column_text(st, 8);
  r.config_text = column_text(st, 9);
  r.config_hash = column_text(st, 10);
  r.software_version = column_text(st, 11);
  r.planned_points = st.getColumn(12).getInt64();
  return r;
}

constexpr const char* kSampleColumns =
    "id, scan_id, ix, iy, x_mm, y_mm, contact_z_mm, depth_mm, tau_before_1_g, tau_before_2_g, "
    "tau_before_3_g, tau_contact_1_g, tau_contact_2_g, tau_contact_3_g, theta_l_rad, delta_rad, "
    "force_x_n, force_y_n, force_z_n, normal_force_n, stiffness_n_per_mm, residual, flags, "
    "probe_order, strategy, started_s, finished_s, recorded_at";

SampleRecord read_sample(const SQLite::Statement& st) {
  SampleRecord s;
  s.id = st.getColumn(0).getInt64();
  s.scan_id = st.getColumn(1).getInt64();
  s.ix = st.getColumn(2).getInt();
  s.iy = st.getColumn(3).getInt();
  s.x_mm = column_real(st, 4);
  s.y_mm = column_real(st, 5);
  s.contact_z_mm = column_real(st, 6);
  s.depth_mm = column_real(st, 7);
  for (int i = 0; i < 3; ++i) {
    s.tau_before_g[static_cast<std::size_t>(i)] = column_real(st, 8 + i);
    s.tau_contact_g[static_cast<std::size_t>(i)] = column_real(st, 11 + i);
  }
  s.theta_l_rad = column_real(st, 14);
  s.delta_rad = column_real(st, 15);
  for (int i = 0; i < 3; ++i) s.force_n[static_cast<std::size_t>(i)] = column_real(st, 16 + i);
  s.normal_force_n = column_real(st, 19);
  s.stiffness_n_per_mm = column_real(st, 20);
  s.residual = column_real(st, 21);
  s.flags = static_cast<std::uint32_t>(st.getColumn(22).getInt64());
  s.probe_order = st.getColumn(23).getInt64();
  s.strategy = column_text(st, 24);
  s.started_s = column_real(st, 25);
  s.finished_s = column_real(st, 26);
  s.recorded_at = column_text(st, 27);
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
  return fmt::format("{:08x}-{:04x}-{:04x}-{:04x}-{:012x}", hi >> 32, (hi >> 16) & 0xFFFF,
                     hi & 0xFFFF, lo >> 48, lo & 0xFFFFFFFFFFFFULL);
}

Repository::Repository(Database& db) : db_(db) {}

std::int64_t Repository::create_scan(const NewScan& scan) {
  try {
    SQLite::Statement st(db_.sql(),
                         "INSERT INTO scans (uuid, started_at, status, operator, sample, notes, strategy, "
                         "config_text, config_hash, software_version, planned_points) "
                         "VALUES (?, ?, 'running', ?, ?, ?, ?, ?, ?, ?, ?)");
    st.bind(1, random_uuid_v4());
    st.bind(2, utc_now_iso8601());
    st.bind(3, scan.operator_name);
    st.bind(4, scan.sample_name);
    st.bind(5, scan.notes);
    st.bind(6, scan.strategy);
    st.bind(7, scan.config_text);
    st.bind(8, config_hash(scan.config_text));
    st.bind(9, scan.software_version);
    st.bind(10, static_cast<int64_t>(scan.planned_points));
    st.exec();
    return db_.sql().getLastInsertRowid();
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "creating a scan");
  }
}

void Repository::set_status(std::int64_t scan_id, ScanStatus status) {
  try {
    SQLite::Statement st(db_.sql(), "UPDATE scans SET status = ?, finished_at = ? WHERE id = ?");
    st.bind(1, to_string(status));
    if (status == ScanStatus::kRunning) {
      st.bind(2);
    } else {
      st.bind(2, utc_now_iso8601());
    }
    st.bind(3, static_cast<int64_t>(scan_id));
    if (st.exec() == 0) {
      throw StorageError(StorageError::Kind::kNoSuchRecord, db_.path().string(), SQLITE_OK, SQLITE_OK,
                         fmt::format("{}: no scan with id {}", db_.path().string(), scan_id));
    }
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "setting a scan's status");
  }
}

std::optional<ScanRecord> Repository::get_scan(std::int64_t scan_id) {
  try {
    SQLite::Statement st(db_.sql(), fmt::format("SELECT {} FROM scans WHERE id = ?", kScanColumns));
    st.bind(1, static_cast<int64_t>(scan_id));
    if (!st.executeStep()) return std::nullopt;
    return read_scan(st);
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "reading a scan");
  }
}

std::optional<ScanRecord> Repository::find_scan_by_uuid(const std::string& uuid) {
  try {
    SQLite::Statement st(db_.sql(), fmt::format("SELECT {} FROM scans WHERE uuid = ?", kScanColumns));
    st.bind(1, uuid);
    if (!st.executeStep()) return std::nullopt;
    return read_scan(st);
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "reading a scan");
  }
}

std::vector<ScanListing> Repository::list_scans() {
  try {
    SQLite::Statement st(db_.sql(),
                         fmt::format("SELECT {}, (SELECT count(*) FROM samples WHERE samples.scan_id = "
                                     "scans.id) FROM scans ORDER BY id DESC",
                                     kScanColumns));
    std::vector<ScanListing> out;
    while (st.executeStep()) {
      out.push_back({read_scan(st), st.getColumn(13).getInt64()});
    }
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing scans");
  }
}

std::int64_t Repository::insert_sample(const SampleRecord& s) {
  try {
    // One statement in autocommit mode is one transaction: it is durable (WAL) when
    // exec() returns, before the next probe starts.
    SQLite::Statement st(
        db_.sql(),
        "INSERT INTO samples (scan_id, ix, iy, x_mm, y_mm, contact_z_mm, depth_mm, tau_before_1_g, "
        "tau_before_2_g, tau_before_3_g, tau_contact_1_g, tau_contact_2_g, tau_contact_3_g, "
        "theta_l_rad, delta_rad, force_x_n, force_y_n, force_z_n, normal_force_n, "
        "stiffness_n_per_mm, residual, flags, probe_order, strategy, started_s, finished_s, "
        "recorded_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
        "?, ?, ?, ?)");
    st.bind(1, static_cast<int64_t>(s.scan_id));
    st.bind(2, s.ix);
    st.bind(3, s.iy);
    bind_real(st, 4, s.x_mm);
    bind_real(st, 5, s.y_mm);
    bind_real(st, 6, s.contact_z_mm);
    bind_real(st, 7, s.depth_mm);
    for (int i = 0; i < 3; ++i) {
      bind_real(st, 8 + i, s.tau_before_g[static_cast<std::size_t>(i)]);
      bind_real(st, 11 + i, s.tau_contact_g[static_cast<std::size_t>(i)]);
    }
    bind_real(st, 14, s.theta_l_rad);
    bind_real(st, 15, s.delta_rad);
    for (int i = 0; i < 3; ++i) bind_real(st, 16 + i, s.force_n[static_cast<std::size_t>(i)]);
    bind_real(st, 19, s.normal_force_n);
    bind_real(st, 20, s.stiffness_n_per_mm);
    bind_real(st, 21, s.residual);
    st.bind(22, static_cast<int64_t>(s.flags));
    st.bind(23, static_cast<int64_t>(s.probe_order));
    st.bind(24, s.strategy);
    bind_real(st, 25, s.started_s);
    bind_real(st, 26, s.finished_s);
    st.bind(27, s.recorded_at.empty() ? utc_now_iso8601() : s.recorded_at);
    st.exec();
    return db_.sql().getLastInsertRowid();
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(),
                           fmt::format("storing the sample of scan {} at grid point ({}, {})",
                                       s.scan_id, s.ix, s.iy));
  }
}

std::vector<SampleRecord> Repository::list_samples(std::int64_t scan_id) {
  try {
    SQLite::Statement st(db_.sql(), fmt::format("SELECT {} FROM samples WHERE scan_id = ? "
                                                "ORDER BY probe_order, id",
                                                kSampleColumns));
    st.bind(1, static_cast<int64_t>(scan_id));
    std::vector<SampleRecord> out;
    while (st.executeStep()) out.push_back(read_sample(st));
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing samples");
  }
}

std::int64_t Repository::count_samples(std::int64_t scan_id) {
  try {
    SQLite::Statement st(db_.sql(), "SELECT count(*) FROM samples WHERE scan_id = ?");
    st.bind(1, static_cast<int64_t>(scan_id));
    st.executeStep();
    return st.getColumn(0).getInt64();
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "counting samples");
  }
}

std::vector<GridIndex> Repository::completed_points(std::int64_t scan_id) {
  try {
    SQLite::Statement st(db_.sql(), "SELECT ix, iy FROM samples WHERE scan_id = ? ORDER BY ix, iy");
    st.bind(1, static_cast<int64_t>(scan_id));
    std::vector<GridIndex> out;
    while (st.executeStep()) out.push_back({st.getColumn(0).getInt(), st.getColumn(1).getInt()});
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing completed grid points");
  }
}

std::int64_t Repository::log_event(std::optional<std::int64_t> scan_id, EventLevel level,
                                   const std::string& kind, const std::string& message) {
  try {
    SQLite::Statement st(db_.sql(),
                         "INSERT INTO events (scan_id, time, level, kind, message) VALUES (?, ?, ?, ?, ?)");
    if (scan_id) {
      st.bind(1, static_cast<int64_t>(*scan_id));
    } else {
      st.bind(1);
    }
    st.bind(2, utc_now_iso8601());
    st.bind(3, to_string(level));
    st.bind(4, kind);
    st.bind(5, message);
    st.exec();
    return db_.sql().getLastInsertRowid();
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "logging an event");
  }
}

std::vector<EventRecord> Repository::list_events(std::int64_t scan_id) {
  try {
    SQLite::Statement st(db_.sql(),
                         "SELECT id, scan_id, time, level, kind, message FROM events WHERE scan_id = ? "
                         "ORDER BY id");
    st.bind(1, static_cast<int64_t>(scan_id));
    std::vector<EventRecord> out;
    while (st.executeStep()) {
      EventRecord e;
      e.id = st.getColumn(0).getInt64();
      e.scan_id = st.getColumn(1).getInt64();
      e.time = column_text(st, 2);
      e.level = event_level_from_string(column_text(st, 3));
      e.kind = column_text(st, 4);
      e.message = column_text(st, 5);
      out.push_back(std::move(e));
    }
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing events");
  }
}

std::int64_t Repository::store_map(const MapRecord& map, const std::vector<PeakRecord>& peaks) {
  try {
    SQLite::Transaction txn(db_.sql(), SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(db_.sql(),
                         "INSERT INTO maps (scan_id, kind, resolution_mm, image_path, grid_csv_path, "
                         "grid_raw_path, created_at) VALUES (?, ?, ?, ?, ?, ?, ?)");
    st.bind(1, static_cast<int64_t>(map.scan_id));
    st.bind(2, map.kind);
    st.bind(3, map.resolution_mm);
    st.bind(4, map.image_path);
    st.bind(5, map.grid_csv_path);
    st.bind(6, map.grid_raw_path);
    st.bind(7, utc_now_iso8601());
    st.exec();
    const std::int64_t map_id = db_.sql().getLastInsertRowid();
    SQLite::Statement pk(db_.sql(),
                         "INSERT INTO peaks (map_id, rank, x_mm, y_mm, stiffness_n_per_mm, "
                         "prominence_n_per_mm, area_mm2, diameter_mm) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    for (const PeakRecord& p : peaks) {
      pk.reset();
      pk.bind(1, static_cast<int64_t>(map_id));
      pk.bind(2, p.rank);
      pk.bind(3, p.x_mm);
      pk.bind(4, p.y_mm);
      pk.bind(5, p.stiffness_n_per_mm);
      pk.bind(6, p.prominence_n_per_mm);
      pk.bind(7, p.area_mm2);
      pk.bind(8, p.diameter_mm);
      pk.exec();
    }
    txn.commit();
    return map_id;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "storing a map");
  }
}

std::vector<MapRecord> Repository::list_maps(std::int64_t scan_id) {
  try {
    SQLite::Statement st(db_.sql(),
                         "SELECT id, scan_id, kind, resolution_mm, image_path, grid_csv_path, "
                         "grid_raw_path, created_at FROM maps WHERE scan_id = ? ORDER BY id");
    st.bind(1, static_cast<int64_t>(scan_id));
    std::vector<MapRecord> out;
    while (st.executeStep()) {
      MapRecord m;
      m.id = st.getColumn(0).getInt64();
      m.scan_id = st.getColumn(1).getInt64();
      m.kind = column_text(st, 2);
      m.resolution_mm = st.getColumn(3).getDouble();
      m.image_path = column_text(st, 4);
      m.grid_csv_path = column_text(st, 5);
      m.grid_raw_path = column_text(st, 6);
      m.created_at = column_text(st, 7);
      out.push_back(std::move(m));
    }
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing maps");
  }
}

std::vector<PeakRecord> Repository::list_peaks(std::int64_t map_id) {
  try {
    SQLite::Statement st(db_.sql(),
                         "SELECT id, map_id, rank, x_mm, y_mm, stiffness_n_per_mm, prominence_n_per_mm, "
                         "area_mm2, diameter_mm FROM peaks WHERE map_id = ? ORDER BY rank");
    st.bind(1, static_cast<int64_t>(map_id));
    std::vector<PeakRecord> out;
    while (st.executeStep()) {
      PeakRecord p;
      p.id = st.getColumn(0).getInt64();
      p.map_id = st.getColumn(1).getInt64();
      p.rank = st.getColumn(2).getInt();
      p.x_mm = st.getColumn(3).getDouble();
      p.y_mm = st.getColumn(4).getDouble();
      p.stiffness_n_per_mm = st.getColumn(5).getDouble();
      p.prominence_n_per_mm = st.getColumn(6).getDouble();
      p.area_mm2 = st.getColumn(7).getDouble();
      p.diameter_mm = st.getColumn(8).getDouble();
      out.push_back(p);
    }
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing peaks");
  }
}

}  // namespace palp::storage

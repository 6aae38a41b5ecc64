#include "palp/storage/push.hpp"

#include <array>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <set>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <utility>

#include <fmt/format.h>

#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/error.hpp"
#include "palp/storage/storage_error.hpp"
#include "push_rows.hpp"
#include "refusal_codes.hpp"

namespace palp::storage {

namespace {

using detail::Row;
using detail::RowBatch;
using detail::TableSpec;
using detail::Value;

// The columns of scans_table() the push reads or maps, found by name.
struct ScanColumns {
  std::size_t uuid, started_at, status, rig, config_hash;
  std::array<std::size_t, 3> calibrations;  // kinematics, load cells, registration
};

const ScanColumns& scan_columns() {
  static const ScanColumns c = [] {
    const TableSpec& s = detail::scans_table();
    const auto at = [&](std::string_view name) { return detail::column_of(s, name); };
    return ScanColumns{
        at("uuid"),
        at("started_at"),
        at("status"),
        at("rig"),
        at("config_hash"),
        {at("kinematics_calibration_id"), at("loadcells_calibration_id"), at("registration_calibration_id")}};
  }();
  return c;
}

const std::string& text_of(const Row& row, std::size_t column) {
  static const std::string empty;
  const auto* s = std::get_if<std::string>(&row.values.at(column));
  return s != nullptr ? *s : empty;
}

bool same_database(const Database& a, const Database& b) {
  if (a.backend() != b.backend()) return false;
  if (a.backend() == sql::Backend::kPostgres) return a.path() == b.path();
  std::error_code ec;
  return std::filesystem::equivalent(a.path(), b.path(), ec);
}

// What of a source scan a pass copies, in one text: its row, and the count and largest id of
// each table under it. Rows are only ever added under a scan, so an equal text means nothing new;
// the one update of rows under it, its samples read at the surface, comes before its status
// turns complete, so the text changes with it.
std::string scan_state(Database& source, std::int64_t scan_id, const Row& scan) {
  std::string state = detail::values_of(scan);
  try {
    sql::StatementLoan st = source.cached(
        "SELECT (SELECT count(*) FROM samples WHERE scan_id = ?1), (SELECT max(id) FROM samples WHERE "
        "scan_id = ?1), "
        "(SELECT count(*) FROM scan_lines WHERE scan_id = ?1), (SELECT max(id) FROM scan_lines WHERE scan_id "
        "= ?1), "
        "(SELECT count(*) FROM surface_contacts WHERE scan_id = ?1), "
        "(SELECT max(id) FROM surface_contacts WHERE scan_id = ?1), "
        "(SELECT count(*) FROM events WHERE scan_id = ?1), (SELECT max(id) FROM events WHERE scan_id = ?1), "
        "(SELECT count(*) FROM maps WHERE scan_id = ?1), (SELECT max(id) FROM maps WHERE scan_id = ?1)");
    st->bind(1, scan_id);
    st->step();
    for (int i = 0; i < 10; ++i) {
      const sql::Column c = st->column(i);
      state += c.is_null() ? std::string("-;") : fmt::format("{};", c.int64());
    }
  } catch (const sql::Error& e) {
    sql::rethrow(e, source.name(), fmt::format("reading what scan {} holds", scan_id));
  }
  return state;
}

// Thrown between two transactions when the caller asked the pass to stop.
struct Stopped {};

// The target's transactions of one scan: each group of rows (a row with its children) goes into
// the open one, which commits once it holds about `limit` rows.
class Transactions {
 public:
  Transactions(Database& db, std::size_t limit, const std::atomic<bool>* stop)
      : db_(db), limit_(limit), stop_(stop) {}
  Transactions(const Transactions&) = delete;
  Transactions& operator=(const Transactions&) = delete;

  // Called before a group's first row.
  void open() {
    if (!txn_) txn_.emplace(db_.connection());
  }
  // Called after a group's last row was given to `batches`.
  void close_group(std::size_t rows, std::initializer_list<RowBatch*> batches) {
    rows_ += rows;
    if (rows_ >= limit_) commit(batches);
  }
  // `may_stop`: end the pass here if the caller asked it to stop.
  void commit(std::initializer_list<RowBatch*> batches, bool may_stop = true) {
    for (RowBatch* b : batches) b->flush();
    if (txn_) txn_->commit();
    txn_.reset();
    rows_ = 0;
    if (may_stop && stop_ != nullptr && stop_->load()) throw Stopped{};
  }

 private:
  Database& db_;
  std::size_t limit_;
  const std::atomic<bool>* stop_;
  std::optional<sql::Transaction> txn_;
  std::size_t rows_ = 0;
};

// The rows of `spec` under the source's scan that the target's scan lacks, in the source's order:
// a row the target has (by TableSpec::key) is matched once, so rows of equal content are copied
// as many times as the source has more of them.
std::vector<Row> missing_rows(Database& source, Database& target, const TableSpec& spec,
                              std::int64_t source_id, std::int64_t target_id, bool target_is_new) {
  std::vector<Row> rows = detail::read_rows(source, spec, source_id);
  if (target_is_new || rows.empty()) return rows;
  std::multiset<std::string> have;
  for (const Row& r : detail::read_rows(target, spec, target_id)) have.insert(detail::key_of(spec, r));
  std::vector<Row> out;
  for (Row& r : rows) {
    const auto it = have.find(detail::key_of(spec, r));
    if (it != have.end()) {
      have.erase(it);
    } else {
      out.push_back(std::move(r));
    }
  }
  return out;
}

// The rows of `spec` under the source's scan that the target's scan has under the same key
// (TableSpec::key) but with other values, each with the target row's id.
std::vector<std::pair<std::int64_t, Row>> changed_rows(Database& source, Database& target,
                                                       const TableSpec& spec, std::int64_t source_id,
                                                       std::int64_t target_id) {
  std::map<std::string, const Row*> have;
  const std::vector<Row> theirs = detail::read_rows(target, spec, target_id);
  for (const Row& r : theirs) have.emplace(detail::key_of(spec, r), &r);
  std::vector<std::pair<std::int64_t, Row>> out;
  for (Row& r : detail::read_rows(source, spec, source_id)) {
    const auto it = have.find(detail::key_of(spec, r));
    if (it != have.end() && detail::values_of(*it->second) != detail::values_of(r))
      out.emplace_back(it->second->id, std::move(r));
  }
  return out;
}

}  // namespace

Pusher::Pusher(Database& source, Database& target, Options options)
    : source_(source), target_(target), options_(options) {
  if (same_database(source, target)) {
    throw std::invalid_argument(
        fmt::format("the push's source and target are one database ({}): nothing to copy", target.name()));
  }
}

Pusher::~Pusher() = default;

std::optional<std::int64_t> Pusher::target_calibration(const std::optional<std::int64_t>& source_id,
                                                       std::int64_t& added) {
  if (!source_id) return std::nullopt;
  if (const auto it = calibrations_.find(*source_id); it != calibrations_.end()) return it->second;
  const TableSpec& spec = detail::calibrations_table();
  const std::optional<Row> row = detail::find_row(source_, spec, "id", Value{*source_id});
  if (!row) {
    // A scan names a calibration its file no longer has: keep the scan, without the reference.
    return std::nullopt;
  }
  std::optional<std::int64_t> id = detail::find_equal_row(target_, spec, *row);
  if (!id) {
    try {
      id = detail::insert_row(target_, spec, 0, *row);
    } catch (const sql::Error& e) {
      sql::rethrow(e, target_.name(), fmt::format("copying calibration {}", *source_id));
    }
    ++added;
  }
  calibrations_.emplace(*source_id, *id);
  return id;
}

PushPass Pusher::push() {
  PushPass pass;
  // One round trip, so that a pass with nothing new (which reads only the source) still finds a
  // lost server.
  try {
    target_.connection().exec("SELECT 1");
  } catch (const sql::Error& e) {
    sql::rethrow(e, target_.name(), "reaching the database");
  }
  const auto add = [&](std::int64_t id) {
    pass.scans.push_back(push_scan(id));
    // A stop ends the pass at a scan's next commit (push_scan returns there), or after a scan
    // that had nothing to commit.
    if (options_.stop != nullptr && options_.stop->load()) throw Stopped{};
  };
  try {
    if (options_.scan_id) {
      add(*options_.scan_id);
    } else {
      std::int64_t added = 0;
      // Every calibration of the file, named by a scan or not: the lab keeps the rig's history.
      for (const Row& r : detail::read_rows(source_, detail::calibrations_table(), 0))
        target_calibration(r.id, added);
      calibrations_added_ += added;
      for (const Row& r : detail::read_rows(source_, detail::scans_table(), 0)) add(r.id);
    }
  } catch (const Stopped&) {
    // What the pass committed is in the target.
    pass.stopped = true;
  }
  pass.calibrations_added = calibrations_added_;
  calibrations_added_ = 0;
  return pass;
}

ScanPush Pusher::push_scan(std::int64_t source_id) {
  const TableSpec& scans = detail::scans_table();
  std::optional<Row> scan = detail::find_row(source_, scans, "id", Value{source_id});
  if (!scan) {
    throw StorageError(StorageError::Kind::kNoSuchRecord, source_.name(), detail::kSqliteOk,
                       detail::kSqliteOk, fmt::format("{}: no scan with id {}", source_.name(), source_id));
  }
  const ScanColumns& col = scan_columns();
  ScanPush out;
  out.uuid = text_of(*scan, col.uuid);
  out.rig = text_of(*scan, col.rig);
  out.source_id = source_id;
  out.status = scan_status_from_string(text_of(*scan, col.status));
  ScanRecord as_record;
  as_record.id = source_id;
  as_record.status = out.status;
  const bool live = live_status(source_.path().string(), as_record) == ScanStatus::kRunning;
  const std::string state = scan_state(source_, source_id, *scan);

  if (const auto it = unchanged_.find(source_id); it != unchanged_.end() && it->second.state == state) {
    out.target_id = it->second.target_id;
    if (!live || !options_.hold_live_scans) held_.erase(out.target_id);
    return out;
  }

  // The scan row as the target is to have it: the source's, its calibration ids the target's.
  Row wanted = *scan;
  std::int64_t calibrations_added = 0;
  for (const std::size_t i : col.calibrations) {
    const auto* id = std::get_if<std::int64_t>(&wanted.values[i]);
    const auto mapped =
        target_calibration(id ? std::optional<std::int64_t>(*id) : std::nullopt, calibrations_added);
    wanted.values[i] = mapped ? Value{*mapped} : Value{};
  }
  calibrations_added_ += calibrations_added;

  std::optional<Row> existing = detail::find_row(target_, scans, "uuid", wanted.values[col.uuid]);
  try {
    if (!existing) {
      Row first = wanted;
      // Not complete before its last row is in.
      if (out.status == ScanStatus::kComplete)
        first.values[col.status] = std::string(to_string(ScanStatus::kInterrupted));
      first.id = detail::insert_row(target_, scans, 0, first);
      existing = first;
      out.created = true;
    } else if (text_of(*existing, col.started_at) != text_of(wanted, col.started_at) ||
               text_of(*existing, col.config_hash) != text_of(wanted, col.config_hash)) {
      throw StorageError(StorageError::Kind::kConstraint, target_.name(), detail::kSqliteConstraint,
                         detail::kSqliteConstraintUnique,
                         fmt::format("{}: scan {} there is another scan than scan {} of {} (started {} with "
                                     "config {}, not {} with {}): nothing of it was pushed",
                                     target_.name(), out.uuid, source_id, source_.name(),
                                     text_of(*existing, col.started_at), text_of(*existing, col.config_hash),
                                     text_of(wanted, col.started_at), text_of(wanted, col.config_hash)));
    }
  } catch (const sql::Error& e) {
    sql::rethrow(e, target_.name(), fmt::format("copying scan {}", out.uuid));
  }
  out.target_id = existing->id;

  // Another push of this scan at the same time would copy the same rows twice: the target's run
  // lock of the scan says which one copies.
  std::optional<ScanRunLock> lock;
  if (auto it = held_.find(out.target_id); it != held_.end()) {
    lock.emplace(std::move(it->second));
    held_.erase(it);
  } else {
    RunLockHolder holder;
    lock = ScanRunLock::try_acquire(target_.path().string(), out.target_id, &holder);
    if (!lock) {
      out.held_by = holder;
      return out;
    }
  }

  if (!copy_rows(out, *existing, wanted)) return out;

  if (live && options_.hold_live_scans) held_.emplace(out.target_id, std::move(*lock));
  unchanged_[source_id] = {state, out.target_id};
  return out;
}

bool Pusher::copy_rows(ScanPush& out, const Row& existing, const Row& wanted) {
  const std::int64_t sid = out.source_id;
  const std::int64_t tid = out.target_id;
  const bool fresh = out.created;
  Transactions txns(target_, options_.rows_per_transaction, options_.stop);
  RowBatch contacts(target_, detail::surface_contacts_table());
  RowBatch curves(target_, detail::curve_readings_table());
  RowBatch readings(target_, detail::readings_table());
  RowBatch peaks(target_, detail::peaks_table());
  RowBatch events(target_, detail::events_table());
  const auto all = {&contacts, &curves, &readings, &peaks, &events};
  bool stopped = false;
  try {
    // The registration's contacts, then the samples with their curves, the lines with their
    // readings, the maps with their peaks, the events: rows without children many to a
    // statement, each parent row with its children in one transaction.
    for (const Row& r : missing_rows(source_, target_, detail::surface_contacts_table(), sid, tid, fresh)) {
      txns.open();
      contacts.add(tid, r);
      txns.close_group(1, all);
    }
    const auto copy_parents = [&](const TableSpec& parent, const TableSpec& child, RowBatch& children,
                                  std::int64_t& parents_added) {
      for (const Row& r : missing_rows(source_, target_, parent, sid, tid, fresh)) {
        txns.open();
        const std::int64_t id = detail::insert_row(target_, parent, tid, r);
        const std::vector<Row> kids = detail::read_rows(source_, child, r.id);
        for (const Row& k : kids) children.add(id, k);
        ++parents_added;
        txns.close_group(1 + kids.size(), all);
      }
    };
    // Samples matched by their grid point but read again since (the curves are as they were).
    if (!fresh) {
      for (const auto& [target_row, r] : changed_rows(source_, target_, detail::samples_table(), sid, tid)) {
        txns.open();
        detail::update_row(target_, detail::samples_table(), target_row, r);
        ++out.samples_updated;
        txns.close_group(1, all);
      }
    }
    copy_parents(detail::samples_table(), detail::curve_readings_table(), curves, out.added.samples);
    copy_parents(detail::lines_table(), detail::readings_table(), readings, out.added.lines);
    copy_parents(detail::maps_table(), detail::peaks_table(), peaks, out.added.maps);
    for (const Row& r : missing_rows(source_, target_, detail::events_table(), sid, tid, fresh)) {
      txns.open();
      events.add(tid, r);
      txns.close_group(1, all);
    }
    txns.commit(all, false);
    // The scan row last, once every row it covers is in.
    if (detail::values_of(existing) != detail::values_of(wanted)) {
      detail::update_row(target_, detail::scans_table(), tid, wanted);
      out.scan_row_updated = true;
    }
  } catch (const sql::Error& e) {
    sql::rethrow(e, target_.name(), fmt::format("copying the rows of scan {}", out.uuid));
  } catch (const Stopped&) {
    stopped = true;
  }
  out.added.surface_contacts = contacts.inserted();
  out.added.curve_readings = curves.inserted();
  out.added.readings = readings.inserted();
  out.added.peaks = peaks.inserted();
  out.added.events = events.inserted();
  return !stopped;
}

void follow(Pusher& pusher, std::chrono::milliseconds interval, const std::atomic<bool>& stop,
            const std::function<void(const PushPass&)>& on_pass) {
  constexpr std::chrono::milliseconds kStep{20};
  while (!stop.load()) {
    on_pass(pusher.push());
    for (auto waited = std::chrono::milliseconds(0); waited < interval && !stop.load(); waited += kStep) {
      std::this_thread::sleep_for(std::min(kStep, interval - waited));
    }
  }
}

}  // namespace palp::storage

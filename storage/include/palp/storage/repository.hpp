#pragma once
// Reads and writes scans, samples, events, maps and peaks, and the surface contacts, lines
// and readings of continuous scans. Every write is its own transaction, committed before the
// call returns, so a process killed at any moment loses nothing that a call reported as stored.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "palp/storage/database.hpp"
#include "palp/storage/records.hpp"

namespace palp::storage {

class Repository {
 public:
  explicit Repository(Database& db);  // the Database must outlive the repository

  // Starts a scan in status "running"; returns its id. The config hash is computed here.
  std::int64_t create_scan(const NewScan& scan);
  // Sets the status; complete/interrupted/failed also set finished_at (now), running clears it
  // (a resumed scan). Throws StorageError(kNoSuchRecord) for an unknown id.
  void set_status(std::int64_t scan_id, ScanStatus status);
  std::optional<ScanRecord> get_scan(std::int64_t scan_id);
  std::optional<ScanRecord> find_scan_by_uuid(const std::string& uuid);
  // Newest first; with a rig, only the scans that rig ran.
  std::vector<ScanListing> list_scans(const std::optional<std::string>& rig = std::nullopt);

  // Inserts and commits one sample with its force-indentation curve (empty: none), in one
  // transaction; returns its id. A second sample for the same scan and grid point throws
  // StorageError(kDuplicate) and stores nothing; an unknown scan id throws
  // StorageError(kConstraint) (foreign key); a non-finite curve reading or a contact_method
  // other than "fit" / "threshold" throws std::invalid_argument, and nothing is stored.
  std::int64_t insert_sample(const SampleRecord& sample, const std::vector<CurveReadingRecord>& curve = {});
  // A sample's curve in the order it was read (empty for samples stored without one).
  std::vector<CurveReadingRecord> list_curve(std::int64_t sample_id);
  // Every curve reading of a scan with its sample, in probe order then reading order.
  std::vector<ScanCurveReading> list_scan_curves(std::int64_t scan_id);
  // Stores, in one transaction, what the surface through a scan's contacts reads at each of
  // `samples` (by id): surface_z_mm, surface_sigma_mm, normal_force_n, stiffness_n_per_mm,
  // modulus_kpa, baseline_n, fit_rms_n; the rest of each row stays as probed. A sample id that
  // is not the scan's throws StorageError(kNoSuchRecord) and stores nothing; an infinite value
  // throws std::invalid_argument naming the sample and the field.
  void update_sample_readings(std::int64_t scan_id, const std::vector<SampleRecord>& samples);
  // In probe order.
  std::vector<SampleRecord> list_samples(std::int64_t scan_id);
  std::int64_t count_samples(std::int64_t scan_id);
  // How the scan's first stored sample found its contact ("fit" or "threshold"); empty when it
  // has none. One row read, for a resume that must go on as the scan began.
  std::optional<std::string> first_contact_method(std::int64_t scan_id);
  // Grid points that already have a sample (for resume), sorted by (ix, iy).
  std::vector<GridIndex> completed_points(std::int64_t scan_id);

  std::int64_t log_event(std::optional<std::int64_t> scan_id, EventLevel level, const std::string& kind,
                         const std::string& message);
  std::vector<EventRecord> list_events(std::int64_t scan_id);

  // Continuous scans (reading_repository.cpp). A resumed scan searches only the lattice
  // points without a stored contact, refits its surface from the contacts once the lattice is
  // complete, and redoes exactly the lines that have no row.
  //
  // Inserts and commits one lattice contact under `scan_id` (the record's scan_id is ignored)
  // before returning its id: the registration stores each contact as it is found. A second
  // contact with the same point_order throws StorageError(kDuplicate) and stores nothing; an
  // unknown scan throws StorageError(kConstraint); a non-finite position or an infinite
  // contact_z_mm throws std::invalid_argument naming the field.
  std::int64_t insert_surface_contact(std::int64_t scan_id, const SurfaceContactRecord& contact);
  //
  // Stores a scan's surface registration lattice in one transaction, under `scan_id` (the
  // records' scan_id is ignored). A scan that already has contacts throws
  // StorageError(kDuplicate) and stores nothing; an unknown scan throws
  // StorageError(kConstraint). A non-finite position, or an infinite contact_z_mm, throws
  // std::invalid_argument naming the field before anything is written.
  void store_surface_contacts(std::int64_t scan_id, const std::vector<SurfaceContactRecord>& contacts);
  // By point_order.
  std::vector<SurfaceContactRecord> list_surface_contacts(std::int64_t scan_id);
  // Stores a line and all its readings in one transaction (the readings' ids and line_id are
  // ignored); returns the line id. A second line with the same scan and line_index throws
  // StorageError(kDuplicate) and stores nothing; an unknown scan throws
  // StorageError(kConstraint). A non-finite reading value throws std::invalid_argument naming
  // the field and the reading before anything is written.
  std::int64_t insert_line(const LineRecord& line, const std::vector<ReadingRecord>& readings);
  // In the order stored, each with its reading_count.
  std::vector<LineRecord> list_lines(std::int64_t scan_id);
  // Line by line in the order stored, each line's in the order given; line_index filled.
  std::vector<ReadingRecord> list_readings(std::int64_t scan_id);
  std::int64_t count_readings(std::int64_t scan_id);

  // Stores a map and its peaks in one transaction; returns the map id.
  std::int64_t store_map(const MapRecord& map, const std::vector<PeakRecord>& peaks);
  std::vector<MapRecord> list_maps(std::int64_t scan_id);   // oldest first
  std::vector<PeakRecord> list_peaks(std::int64_t map_id);  // by rank

 private:
  Database& db_;
};

// UTC now as ISO 8601 with milliseconds, e.g. 2026-12-12T05:21:33.123Z.
std::string utc_now_iso8601();
// A random version-4 UUID in its canonical 36-character form.
std::string random_uuid_v4();

}  // namespace palp::storage

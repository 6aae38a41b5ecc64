#pragma once
// One probed point's force-indentation curve, as the console shows it when a point of a scan's
// map is clicked: the sample there (the nearest one, or the one at a grid index), its curve's
// readings with their indentation from the fitted contact, and how its contact was obtained.

#include <cstddef>
#include <optional>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

// A point of the scan in its coordinates (the sample's with a registration, else the stage's).
struct PointMm {
  double x_mm = 0.0;
  double y_mm = 0.0;
};
using CurveWhere = std::variant<storage::GridIndex, PointMm>;

struct SampleCurve {
  storage::SampleRecord sample;
  std::vector<storage::ScanCurveReading> readings;  // as read; empty: the sample has no curve
  // true: the sample's contact_z_mm was fitted to these readings; false: it is where the force
  // crossed probe.contact_threshold_g (a threshold scan, one stored before curves, or a
  // continuous scan's grid point, which has no curve of its own).
  bool fitted_contact = false;
};

// The index of the sample nearest `where` (a point: by distance in x and y; a grid index: the
// sample at it), the last probed of equally near ones (a point probed again on resuming); none
// for no sample at a grid index or no sample at all.
std::optional<std::size_t> pick_sample(const std::vector<storage::SampleRecord>& samples,
                                       const CurveWhere& where);

// The curve of the scan's sample `where` picks among the points its map is made of (map_input:
// the probes, or a continuous scan's readings binned onto the grid); none when it picks none.
// Throws core::ConfigError for a stored config that no longer parses.
std::optional<SampleCurve> find_sample_curve(storage::Repository& repository, const storage::ScanRecord& scan,
                                             const CurveWhere& where);

// {"scan_id", "sample": the sample as export_columns name it, "flag_names": [...], "contact":
// "surface" | "fit" | "threshold_crossing" (where its numbers were read), "columns": curve_reading_columns' names, "readings": [...]}.
nlohmann::json sample_curve_json(const storage::ScanRecord& scan, const SampleCurve& curve);

}  // namespace palp::scan

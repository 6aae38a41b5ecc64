#pragma once
// What map making is handed: the points with their values and how they become a map, plus a
// continuous scan's readings binned onto the grid. map_input is the one place that knows which
// strategy stores what; build_scan_maps, make_scan_map and the console's images map what it
// gives, whatever strategy made the scan.

#include <cstddef>
#include <optional>
#include <vector>

#include "palp/mapping/scan/maps/continuous_bins.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

struct MapInput {
  enum class Model {
    kMeasuredGrid,  // the values on the grid as they are (flagged and missing points masked)
    kPosterior,     // the Gaussian-process posterior of the values replayed in order (adaptive_map.hpp)
  };
  Model model = Model::kMeasuredGrid;
  std::vector<storage::SampleRecord> samples;  // in probe order
  // A continuous scan's readings on the grid (its samples are the bins' means), for the
  // friction-ratio map and the bins' CSV; and how many readings it stored (flagged ones included).
  std::optional<ContinuousBins> bins;
  std::size_t readings = 0;
};

// Samples at hand of a scan of `config` (its samples so far, in probe order; for a continuous scan
// the grid samples a stored scan's map_input gives), without bins.
MapInput map_input(const ScanConfig& config, std::vector<storage::SampleRecord> samples);

// A stored scan's: its probes, or for a continuous scan its readings binned onto the grid
// (continuous_map.hpp), one sample per grid point with readings. Throws core::ConfigError for a
// stored config that no longer parses.
MapInput map_input(storage::Repository& repository, const storage::ScanRecord& scan);

}  // namespace palp::scan

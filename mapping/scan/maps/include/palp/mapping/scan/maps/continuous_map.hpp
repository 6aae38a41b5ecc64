#pragma once
// The map of a stored continuous scan: its readings binned onto the scan's grid (1 mm across
// the lines at the default step, continuous.bin_mm along them), each grid point's mean becoming
// the value a discrete probe would have given, so that the same spline, heatmap, peaks, CSV and
// float grids follow as for a raster scan; plus the friction-ratio map (friction / normal, an
// estimate of mu) and the bins themselves with their count and spread (<stem>_bins.csv).
//
// Readings flagged feed_hold are left out; grid points without a reading (the rest of a line
// the force limit cut, lines not slid yet) are missing and masked.

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "palp/mapping/field/reading_bins.hpp"
#include "palp/mapping/scan/maps/continuous_bins.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

struct StoredContinuous {
  field::RowAxis axis = field::RowAxis::kX;
  std::vector<storage::LineRecord> lines;
  std::vector<storage::ReadingRecord> readings;
};
StoredContinuous load_continuous(storage::Repository& repository, std::int64_t scan_id);

// The bins of a stored continuous scan of `config`.
ContinuousBins bin_stored(const ScanConfig& config, const StoredContinuous& stored);

// Each grid point with readings as the sample a discrete probe would have stored there: its
// mean stiffness, its normal force at the probe depth, in the scan's coordinates.
std::vector<storage::SampleRecord> continuous_grid_samples(const ScanConfig& config,
                                                           const ContinuousBins& bins);

// What a stored continuous scan's maps are made from: its bins and their grid samples (empty
// before its first line, or when no reading lies on the grid).
struct ContinuousMapInput {
  ContinuousBins bins;
  std::vector<storage::SampleRecord> samples;
  std::size_t readings = 0;  // stored, flagged ones included
};
ContinuousMapInput continuous_map_input(storage::Repository& repository, const storage::ScanRecord& scan);

// Writes the bins (ix, iy, x_mm, y_mm, count, mean and spread of the stiffness and of the
// friction ratio) as CSV. Throws std::runtime_error naming a file that cannot be written.
void write_bins_csv(const ContinuousBins& bins, const std::filesystem::path& path);

}  // namespace palp::scan

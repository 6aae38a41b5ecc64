#include "palp/mapping/scan/maps/map_input.hpp"

#include <utility>

#include <fmt/format.h>

#include "palp/mapping/scan/maps/continuous_map.hpp"

namespace palp::scan {

MapInput map_input(const ScanConfig& config, std::vector<storage::SampleRecord> samples) {
  MapInput input;
  // An adaptive scan's map is its posterior, rebuilt from the samples in probe order.
  if (config.scan.strategy == Strategy::kAdaptive) input.model = MapInput::Model::kPosterior;
  input.samples = std::move(samples);
  return input;
}

MapInput map_input(storage::Repository& repository, const storage::ScanRecord& scan) {
  const ScanConfig config = parse_scan_config(scan.config_text, fmt::format("scan {}", scan.id));
  if (config.scan.strategy != Strategy::kContinuous)
    return map_input(config, repository.list_samples(scan.id));
  // The readings binned onto the grid stand in for the probes.
  ContinuousMapInput continuous = continuous_map_input(repository, scan);
  MapInput input = map_input(config, std::move(continuous.samples));
  input.bins = std::move(continuous.bins);
  input.readings = continuous.readings;
  return input;
}

}  // namespace palp::scan

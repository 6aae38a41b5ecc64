#include "palp/mapping/scan/maps/adaptive_map.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "palp/mapping/field/stiffness_grid.hpp"
#include "palp/mapping/scan/plan/adaptive_sequence.hpp"

namespace palp::scan {

field::FieldGeometry region_geometry(const RegionConfig& region) {
  field::FieldGeometry g;
  g.nx = region.nx();
  g.ny = region.ny();
  g.x0_mm = region.origin_mm[0];
  g.y0_mm = region.origin_mm[1];
  g.step_mm = region.step_mm;
  return g;
}

adaptive::AdaptivePosterior adaptive_posterior(const ScanConfig& config,
                                               std::span<const adaptive::ProbeRecord> probes_in_order) {
  if (probes_in_order.empty()) throw std::invalid_argument("adaptive posterior: no samples");
  const auto sequence = make_adaptive_sequence(config);
  for (const adaptive::ProbeRecord& p : probes_in_order)
    sequence->observe({p.ix, p.iy}, p.stiffness_n_per_mm);
  return adaptive::posterior_of(sequence->planner(), region_geometry(config.region), probes_in_order);
}

ScanMaps build_scan_maps(const ScanConfig& config, const MapInput& input, const field::MapOptions& options) {
  const std::vector<storage::SampleRecord>& samples = input.samples;
  if (input.model == MapInput::Model::kPosterior) {
    std::vector<adaptive::ProbeRecord> probes;
    probes.reserve(samples.size());
    for (const auto& s : samples) probes.push_back({s.ix, s.iy, s.stiffness_n_per_mm});
    adaptive::AdaptivePosterior posterior = adaptive_posterior(config, probes);
    field::StiffnessMap map = adaptive::posterior_mean_map(posterior, options);
    return {std::move(map), std::move(posterior)};
  }
  std::vector<field::GridRecord> records;
  records.reserve(samples.size());
  for (const auto& s : samples) {
    records.push_back(
        {s.ix, s.iy, s.stiffness_n_per_mm, s.flags != 0 || !std::isfinite(s.stiffness_n_per_mm)});
  }
  return {field::build_stiffness_map(
              field::StiffnessGrid::from_records(region_geometry(config.region), records), options),
          std::nullopt};
}

}  // namespace palp::scan

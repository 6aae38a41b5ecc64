#pragma once
// The maps of a stored scan. An adaptive scan's map is its posterior (posterior_maps.hpp),
// rebuilt by replaying the stored samples, in probe order, into the strategy the scan's
// configuration describes: the same updates and refits the scan itself ran, so the map of a
// stored scan (`palpate map ID`) equals the one made at the end of `palpate scan`.

#include <optional>
#include <span>

#include "palp/mapping/adaptive/posterior_maps.hpp"
#include "palp/mapping/field/scalar_field.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "palp/mapping/scan/maps/map_input.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"

namespace palp::scan {

// Throws core::ConfigError for a bad [adaptive] table and std::invalid_argument for no
// samples, a sample outside the grid or a point probed twice.
[[nodiscard]] adaptive::AdaptivePosterior adaptive_posterior(
    const ScanConfig& config, std::span<const adaptive::ProbeRecord> probes_in_order);

// The scan's field geometry (region origin, step, nx x ny).
[[nodiscard]] field::FieldGeometry region_geometry(const RegionConfig& region);

// The maps of what a scan of `config` has to map (map_input.hpp): the measured grid, or the
// posterior of the samples in probe order.
struct ScanMaps {
  field::StiffnessMap stiffness;  // raster: the measured grid (flagged and unprobed points masked);
                                  // adaptive: the posterior mean (nothing masked)
  std::optional<adaptive::AdaptivePosterior> posterior;  // adaptive scans only
};
[[nodiscard]] ScanMaps build_scan_maps(const ScanConfig& config, const MapInput& input,
                                       const field::MapOptions& options = {});

}  // namespace palp::scan

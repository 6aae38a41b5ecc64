#include "compare_maps.hpp"

#include "palp/mapping/scan/adaptive_map.hpp"
#include "palp/mapping/scan/adaptive_sequence.hpp"

namespace palp::mapping::detail {

std::vector<Peak> scan_map_peaks(const ScanConfig& config, std::span<const storage::SampleRecord> samples,
                                 ProbeSequence* live) {
  if (auto* adaptive = dynamic_cast<AdaptiveSequence*>(live)) {
    std::vector<ProbeRecord> probes;
    probes.reserve(samples.size());
    for (const auto& s : samples) probes.push_back({s.ix, s.iy, s.stiffness_n_per_mm});
    return posterior_mean_map(posterior_of(adaptive->planner(), region_geometry(config.region), probes))
        .peaks;
  }
  return build_scan_maps(config, samples).stiffness.peaks;
}

}  // namespace palp::mapping::detail

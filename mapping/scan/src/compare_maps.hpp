#pragma once
// The peaks of a stored scan's map, behind a narrow header, so that compare.cpp (which runs
// scans) does not pull in the map and rendering headers.

#include <span>
#include <vector>

#include "palp/mapping/field/peaks.hpp"
#include "palp/mapping/scan/probe_sequence.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"

namespace palp::mapping::detail {

// build_scan_maps(config, samples).stiffness.peaks (adaptive_map.hpp); for an adaptive scan whose
// strategy object is still at hand (`live`, the sequence that ran it), its posterior is used
// directly instead of replaying the samples (the same result, since the planner is
// deterministic, at half the cost).
[[nodiscard]] std::vector<Peak> scan_map_peaks(const ScanConfig& config,
                                               std::span<const storage::SampleRecord> samples,
                                               ProbeSequence* live = nullptr);

}  // namespace palp::mapping::detail

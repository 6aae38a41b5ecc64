#pragma once
// The probe sequence a scan configuration asks for: the planner's serpentine raster, or
// the adaptive (Gaussian-process) strategy.

#include <memory>

#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/probe_sequence.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {

std::unique_ptr<ProbeSequence> make_probe_sequence(const ScanConfig& config, const ScanPlan& plan);

}  // namespace palp::scan

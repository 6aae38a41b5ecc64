#pragma once
// What every way of running a scan does before its session: the probe sequence and the
// probing configuration from the config (no device, no database), then the scan's row.

#include <cstdint>
#include <memory>
#include <string_view>

#include "palp/core/types.hpp"
#include "palp/mapping/scan/plan/probe_sequence.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

// robot.configuration as given, or for "auto" the configuration best for sensing along the
// contact normal (best_sensing_configuration).
core::Configuration choose_probing_configuration(const ScanConfig& config);

struct ScanStart {
  std::unique_ptr<ProbeSequence> sequence;  // the planned grid in the config's strategy's order
  core::Configuration psi;                  // choose_probing_configuration
};

// Plans the config's grid, makes its probe sequence and chooses the probing configuration.
ScanStart prepare_scan(const ScanConfig& config);

// Records a new scan of config, status "running", planned for the sequence's points; returns
// its id.
std::int64_t create_scan_row(storage::Repository& repository, const ScanConfig& config,
                             const ProbeSequence& sequence, std::string_view software_version);

}  // namespace palp::scan

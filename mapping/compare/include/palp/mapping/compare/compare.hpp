#pragma once
// Raster against adaptive on one simulated phantom: each strategy runs a whole scan through the
// ordinary session (in-process simulator, instant clock, a scratch database), its map is made
// as `palpate map` makes it, and its peaks are scored against the simulator's ground truth (the
// balls' centres in stage XY).
//
// Scoring: balls and peaks are paired greedily, nearest first, each used once, only closer than
// false_beyond_mm. A ball is found when its pair is within found_within_mm, otherwise missed. A
// peak left unpaired is false (farther than false_beyond_mm from every ball, or a second peak on
// a ball that already has one: either would be read as another inclusion).

#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "palp/mapping/field/peaks.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/continuous_scan.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/repository.hpp"

namespace palp::compare {

struct PeakMatchOptions {
  double found_within_mm = 1.0;
  double false_beyond_mm = 3.0;
};

struct PeakScore {
  int peaks_found = 0;  // peaks of the map
  int balls = 0;
  int found = 0;   // balls with a peak within found_within_mm
  int missed = 0;  // balls - found
  int false_peaks = 0;
  double max_error_mm = 0.0;  // largest ball-to-peak distance over paired balls (0 if none)
  std::vector<std::optional<double>> errors_mm;  // per ball, empty when unpaired
};

[[nodiscard]] PeakScore score_peaks(std::span<const field::Peak> peaks,
                                    std::span<const Eigen::Vector2d> balls_xy_mm,
                                    const PeakMatchOptions& options = {});

// Young's modulus on the same grid (docs/measurement.md): the median of the measured points and
// the modulus map's peaks (values in kPa). Empty (NaN median) when no point has a modulus.
struct ModulusSummary {
  double median_kpa = std::numeric_limits<double>::quiet_NaN();
  std::vector<field::Peak> peaks;
};

struct StrategyRun {
  scan::Strategy strategy = scan::Strategy::kRaster;
  scan::ScanEnd end = scan::ScanEnd::kComplete;
  int probes = 0;
  double duration_s = 0.0;  // simulated physical duration of the scan
  double host_s = 0.0;      // wall time on this computer (scan and map)
  std::vector<field::Peak> peaks;
  // Ground truth, in the scan's coordinates (the sample's when the scan runs with a registration).
  std::vector<Eigen::Vector2d> balls_xy_mm;
  PeakScore score;
  ModulusSummary modulus;
};

// `config` with scan.strategy set and the simulator's clock made instant, text included (the
// stored config describes what ran), and the stored records its [calibration] chooses applied
// from the database at `db_path` (scan/plan/calibration_choice.hpp; a registered sample's
// region is the sample's). Throws core::ConfigError if the devices are not all the in-process
// simulator, or for a chosen record that database does not hold.
[[nodiscard]] scan::ScanConfig simulated_variant(const scan::ScanConfig& config, scan::Strategy strategy,
                                                 const std::string& db_path);

// Runs one scan of `config` (see simulated_variant) through the scan's lifecycle into the
// database at `db_path` and scores its map. Throws std::runtime_error if the simulator cannot be
// opened or the scan does not complete.
[[nodiscard]] StrategyRun run_simulated_strategy(const scan::ScanConfig& config, scan::Strategy strategy,
                                                 const std::string& db_path,
                                                 const PeakMatchOptions& match = {});

// Continuous palpation of the same phantom (continuous_scan.hpp): a continuous scan of the
// simulated variant of `config` through the scan's lifecycle into the database at `db_path`, its
// stored readings binned onto the config's grid and mapped as a raster's samples are, the peaks
// scored the same way. Throws std::runtime_error if the simulator cannot
// be opened or the procedure does not complete.
struct ContinuousRun {
  int samples = 0;  // load-cell readings placed on the map
  int lines = 0;
  field::RowAxis axis = field::RowAxis::kX;
  double duration_s = 0.0;      // simulated physical duration, registration included
  double registration_s = 0.0;  // of it, the surface registration
  double host_s = 0.0;
  std::vector<field::Peak> peaks;
  std::vector<Eigen::Vector2d> balls_xy_mm;  // as StrategyRun's
  PeakScore score;
  ModulusSummary modulus;
};
// The procedure's options are the config's [continuous] table (continuous_options).
[[nodiscard]] ContinuousRun run_simulated_continuous(const scan::ScanConfig& config,
                                                     const std::string& db_path,
                                                     const PeakMatchOptions& match = {});
// As to_json(StrategyRun), with "samples", "lines", "row_axis" and "registration_s" instead of
// "probes".
[[nodiscard]] nlohmann::json to_json(const ContinuousRun& run);

// {"probes", "duration_s", "host_s", "peaks_found", "max_error_mm", "false_peaks", "missed",
//  "balls", "errors_mm": [per ball, null when unpaired], "peaks": [...],
//  "modulus": {"median_kpa", "peaks": [{"x_mm", "y_mm", "modulus_kpa", "diameter_mm"}]}}
[[nodiscard]] nlohmann::json to_json(const StrategyRun& run);

}  // namespace palp::compare

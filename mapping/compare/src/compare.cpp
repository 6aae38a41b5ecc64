#include "palp/mapping/compare/compare.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "palp/config/document.hpp"
#include "palp/config/strict_table.hpp"
#include "palp/config/toml_document.hpp"
#include "palp/core/config_error.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/field/peak_json.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"
#include "palp/mapping/scan/maps/continuous_map.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "palp/mapping/scan/plan/calibration_choice.hpp"
#include "palp/mapping/scan/session/scan_lifecycle.hpp"

namespace palp::compare {
namespace {

toml::table& subtable(toml::table& parent, const char* name) {
  if (!parent.contains(name)) parent.insert(name, toml::table{});
  toml::table* t = parent[name].as_table();
  if (!t)
    throw core::ConfigError(name,
                            fmt::format("must be a table, got {}", config::type_name(*parent.get(name))));
  return *t;
}

}  // namespace

PeakScore score_peaks(std::span<const field::Peak> peaks, std::span<const Eigen::Vector2d> balls_xy_mm,
                      const PeakMatchOptions& options) {
  PeakScore s;
  s.peaks_found = static_cast<int>(peaks.size());
  s.balls = static_cast<int>(balls_xy_mm.size());
  s.errors_mm.assign(balls_xy_mm.size(), std::nullopt);
  struct Pair {
    double distance_mm;
    std::size_t ball;
    std::size_t peak;
  };
  std::vector<Pair> pairs;
  for (std::size_t b = 0; b < balls_xy_mm.size(); ++b) {
    for (std::size_t p = 0; p < peaks.size(); ++p) {
      const double d = (Eigen::Vector2d(peaks[p].x_mm, peaks[p].y_mm) - balls_xy_mm[b]).norm();
      if (d <= options.false_beyond_mm) pairs.push_back({d, b, p});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.distance_mm != b.distance_mm ? a.distance_mm < b.distance_mm
                                          : (a.ball != b.ball ? a.ball < b.ball : a.peak < b.peak);
  });
  std::vector<bool> peak_used(peaks.size(), false);
  for (const Pair& pr : pairs) {
    if (s.errors_mm[pr.ball] || peak_used[pr.peak]) continue;
    s.errors_mm[pr.ball] = pr.distance_mm;
    peak_used[pr.peak] = true;
    s.max_error_mm = std::max(s.max_error_mm, pr.distance_mm);
    if (pr.distance_mm <= options.found_within_mm) ++s.found;
  }
  s.missed = s.balls - s.found;
  s.false_peaks = static_cast<int>(std::count(peak_used.begin(), peak_used.end(), false));
  return s;
}

scan::ScanConfig simulated_variant(const scan::ScanConfig& config, scan::Strategy strategy,
                                   const std::string& db_path) {
  if (!config.devices.all_simulated()) {
    throw core::ConfigError("devices",
                            "compare runs on the in-process simulator: every device must be \"sim\"");
  }
  // The generated configuration is the file's, through the one entry point, with two keys set.
  toml::table root = config::toml_root(config::parse_toml(config.text, config.source));
  subtable(root, "scan").insert_or_assign("strategy", std::string(to_string(strategy)));
  subtable(subtable(root, "simulator"), "clock").insert_or_assign("mode", std::string("instant"));
  std::ostringstream text;
  text << "# " << config.source << ", strategy \"" << to_string(strategy) << "\", instant simulated clock\n"
       << toml::toml_formatter(root) << "\n";
  scan::ScanConfig variant =
      scan::parse_scan_config(text.str(), fmt::format("{} ({})", config.source, to_string(strategy)));
  scan::apply_calibrations_from_file(variant, db_path);
  return variant;
}

namespace {

// One scan of the simulated variant through the scan's lifecycle, into the database at
// `db_path`; the simulator kept open for its phantom's truth.
struct SimulatedScan {
  std::optional<rig::OpenedRig> opened;
  std::optional<scan::ScanLifecycle> life;
  scan::ScanResult result;
};

void run_simulated(SimulatedScan& run, const scan::ScanConfig& cfg, const std::string& db_path) {
  run.life.emplace(cfg, db_path, "compare");
  auto begun = run.life->begin(scan::open_rig_into(run.opened));
  if (!begun) throw std::runtime_error("simulator: " + begun.error().describe());
  const std::atomic<bool> stop{false};
  const scan::ScanOutcome outcome = run.life->run(
      {.stop = &stop, .pause = nullptr, .on_progress = {}, .on_event = {}, .on_storage_failure = {}});
  if (outcome.storage_failure) throw std::runtime_error(outcome.storage_failure->what());
  run.result = outcome.result;
  if (run.result.end != scan::ScanEnd::kComplete) {
    throw std::runtime_error(
        fmt::format("{} scan did not complete: {}{}", to_string(cfg.scan.strategy), to_string(run.result.end),
                    run.result.error ? ": " + run.result.error->describe() : std::string()));
  }
}

// The modulus map of `input`'s samples on the scan's grid, as `palpate map` makes it.
ModulusSummary modulus_of(const scan::ScanConfig& cfg, scan::MapInput input) {
  ModulusSummary out;
  const std::optional<scan::ModulusRange> range = scan::measured_modulus_range(input.samples);
  if (!range) return out;
  out.median_kpa = range->median_kpa;
  input.bins.reset();
  for (storage::SampleRecord& s : input.samples) s.stiffness_n_per_mm = s.modulus_kpa;
  out.peaks = scan::build_scan_maps(cfg, input).stiffness.peaks;
  return out;
}

// The simulator's ball centres where the scan's map places them: through the registration's
// inverse when the scan's region is the sample's.
std::vector<Eigen::Vector2d> balls_in_scan_frame(const scan::ScanConfig& cfg, const SimulatedScan& sim) {
  std::vector<Eigen::Vector2d> out;
  for (const Eigen::Vector2d& b : sim.opened->simulator->world().inclusion_stage_xy_mm()) {
    const rig::Array2 xy = scan::scan_xy_mm(cfg.calibration, b.x(), b.y());
    out.emplace_back(xy[0], xy[1]);
  }
  return out;
}

}  // namespace

StrategyRun run_simulated_strategy(const scan::ScanConfig& config, scan::Strategy strategy,
                                   const std::string& db_path, const PeakMatchOptions& match) {
  const auto t0 = std::chrono::steady_clock::now();
  const scan::ScanConfig cfg = simulated_variant(config, strategy, db_path);
  SimulatedScan sim;
  run_simulated(sim, cfg, db_path);
  StrategyRun run;
  run.strategy = strategy;
  run.end = sim.result.end;
  // The balls' stage XY depend on the robot's pose (the tip's place): read them now that the
  // session holds psi, not at power-up (straight robot).
  run.balls_xy_mm = balls_in_scan_frame(sim.life->config(), sim);
  run.probes = sim.result.total_samples;
  run.duration_s = sim.result.physical_duration_s;
  // Mapped as `palpate map` maps the stored scan: an adaptive scan's posterior mean from its
  // samples replayed into the planner, a raster's measured grid.
  const auto samples = sim.life->repository().list_samples(sim.life->scan_id());
  const scan::MapInput input = scan::map_input(sim.life->config(), samples);
  run.peaks = scan::build_scan_maps(sim.life->config(), input).stiffness.peaks;
  run.score = score_peaks(run.peaks, run.balls_xy_mm, match);
  run.modulus = modulus_of(sim.life->config(), input);
  run.host_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

ContinuousRun run_simulated_continuous(const scan::ScanConfig& config, const std::string& db_path,
                                       const PeakMatchOptions& match) {
  const auto t0 = std::chrono::steady_clock::now();
  const scan::ScanConfig cfg = simulated_variant(config, scan::Strategy::kContinuous, db_path);
  SimulatedScan sim;
  run_simulated(sim, cfg, db_path);
  ContinuousRun run;
  run.balls_xy_mm = balls_in_scan_frame(sim.life->config(), sim);
  storage::Repository& repository = sim.life->repository();
  const scan::StoredContinuous stored = scan::load_continuous(repository, sim.life->scan_id());
  run.samples = static_cast<int>(stored.readings.size());
  run.lines = static_cast<int>(stored.lines.size());
  run.axis = stored.axis;
  run.duration_s = sim.result.physical_duration_s;
  run.registration_s = sim.result.registration_s;
  const field::FieldGeometry grid = scan::region_geometry(cfg.region);
  const scan::ContinuousBins bins = scan::bin_stored(cfg, stored);
  run.peaks =
      field::build_stiffness_map(field::StiffnessGrid::from_records(grid, bins.stiffness.records())).peaks;
  run.score = score_peaks(run.peaks, run.balls_xy_mm, match);
  run.modulus = modulus_of(cfg, scan::map_input(repository, *repository.get_scan(sim.life->scan_id())));
  run.host_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

namespace {

nlohmann::json modulus_json(const ModulusSummary& m) {
  nlohmann::json peaks = nlohmann::json::array();
  for (const field::Peak& p : m.peaks)
    peaks.push_back({{"x_mm", p.x_mm},
                     {"y_mm", p.y_mm},
                     {"modulus_kpa", p.stiffness_n_per_mm},
                     {"diameter_mm", p.diameter_mm}});
  return {
      {"median_kpa", std::isfinite(m.median_kpa) ? nlohmann::json(m.median_kpa) : nlohmann::json(nullptr)},
      {"peaks", peaks}};
}

nlohmann::json score_json(const PeakScore& score, const std::vector<field::Peak>& found) {
  nlohmann::json errors = nlohmann::json::array();
  for (const auto& e : score.errors_mm) errors.push_back(e ? nlohmann::json(*e) : nlohmann::json(nullptr));
  // The comparison reports where each peak is, how strong and how wide; not its area.
  nlohmann::json peaks = found;
  for (auto& p : peaks) p.erase("area_mm2");
  return {{"peaks_found", score.peaks_found},
          {"max_error_mm", score.max_error_mm},
          {"false_peaks", score.false_peaks},
          {"missed", score.missed},
          {"balls", score.balls},
          {"errors_mm", errors},
          {"peaks", peaks}};
}

}  // namespace

nlohmann::json to_json(const ContinuousRun& run) {
  nlohmann::json j = score_json(run.score, run.peaks);
  j["samples"] = run.samples;
  j["lines"] = run.lines;
  j["row_axis"] = to_string(run.axis);
  j["duration_s"] = run.duration_s;
  j["registration_s"] = run.registration_s;
  j["host_s"] = run.host_s;
  j["modulus"] = modulus_json(run.modulus);
  return j;
}

nlohmann::json to_json(const StrategyRun& run) {
  nlohmann::json j = score_json(run.score, run.peaks);
  j["probes"] = run.probes;
  j["duration_s"] = run.duration_s;
  j["host_s"] = run.host_s;
  j["modulus"] = modulus_json(run.modulus);
  return j;
}

}  // namespace palp::compare

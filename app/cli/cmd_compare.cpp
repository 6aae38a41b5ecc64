// `palpate compare --config FILE [--strategies raster,adaptive,continuous] [--json]`: strategies on
// the same simulated phantom. Raster and adaptive scans run through the ordinary session on the
// in-process simulator with an instant clock, into a scratch database (or --db FILE to keep
// them); continuous palpation runs its procedure on the same simulator; each map's peaks are
// scored against the simulator's ball centres (mapping/compare.hpp).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "palp/core/config_error.hpp"
#include "palp/mapping/compare/compare.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"

namespace palp::cli {
namespace {

struct CompareOptions {
  std::string config_path;
  std::string db_path;  // empty: a scratch database, removed afterwards
  std::string strategies = "raster,adaptive";
  bool json = false;
};

// One strategy's figures, whichever way it ran.
struct Row {
  std::string name;
  std::optional<int> probes;  // discrete strategies
  int samples = 0;
  double duration_s = 0.0;
  compare::PeakScore score;
  std::vector<Eigen::Vector2d> balls;
  nlohmann::json json;
  compare::ModulusSummary modulus;
};

Row row_of(const compare::StrategyRun& run) {
  return {scan::to_string(run.strategy), run.probes, run.probes, run.duration_s, run.score, run.balls_xy_mm,
          compare::to_json(run),         run.modulus};
}

Row row_of(const compare::ContinuousRun& run) {
  return {"continuous", std::nullopt,    run.samples,           run.duration_s,
          run.score,    run.balls_xy_mm, compare::to_json(run), run.modulus};
}

// "raster,adaptive": each known name once, in the order given.
std::vector<std::string> parse_strategies(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name != "raster" && name != "adaptive" && name != "continuous")
      throw UsageError("--strategies: unknown strategy '" + name + "' (raster, adaptive, continuous)");
    if (std::find(out.begin(), out.end(), name) != out.end())
      throw UsageError("--strategies: '" + name + "' is named twice");
    out.push_back(name);
  }
  if (out.empty()) throw UsageError("--strategies: names no strategy");
  return out;
}

// A scratch folder removed when the comparison ends, whatever happens.
class ScratchDirectory {
 public:
  ScratchDirectory() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / fmt::format("palpate-compare-{:08x}{:08x}", rd(), rd());
    std::filesystem::create_directories(path_);
  }
  ~ScratchDirectory() {
    std::error_code ec;  // best effort: a leftover temp folder is not worth failing for
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::string hms(double seconds) {
  const long s = std::lround(seconds);
  return fmt::format("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60);
}

std::string error_cell(const std::optional<double>& e) {
  return e ? fmt::format("{:.2f}", *e) : std::string("-");
}

void print_table(const std::vector<Row>& rows, std::ostream& out) {
  out << fmt::format("{:<11} {:>7} {:>8} {:>10} {:>11} {:>6} {:>6} {:>7} {:>6} {:>13}\n", "strategy",
                     "probes", "samples", "duration", "duration_s", "peaks", "found", "missed", "false",
                     "max_error_mm");
  for (const Row& r : rows) {
    out << fmt::format("{:<11} {:>7} {:>8} {:>10} {:>11.1f} {:>6} {:>6} {:>7} {:>6} {:>13.2f}\n", r.name,
                       r.probes ? std::to_string(*r.probes) : std::string("-"), r.samples, hms(r.duration_s),
                       r.duration_s, r.score.peaks_found, r.score.found, r.score.missed, r.score.false_peaks,
                       r.score.max_error_mm);
  }
  const Row& first = rows.front();
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const Row& r = rows[i];
    out << fmt::format("{}/{}: {:.1f}% of the time", r.name, first.name,
                       first.duration_s > 0.0 ? 100.0 * r.duration_s / first.duration_s : 0.0);
    if (r.probes && first.probes)
      out << fmt::format(", {:.1f}% of the probes", 100.0 * *r.probes / std::max(1, *first.probes));
    out << "\n";
  }
  out << fmt::format("{:<5} {:>8} {:>8}", "ball", "x_mm", "y_mm");
  for (const Row& r : rows) out << fmt::format(" {:>16}", r.name + "_error_mm");
  out << "\n";
  for (std::size_t i = 0; i < first.balls.size(); ++i) {
    out << fmt::format("{:<5} {:>8.2f} {:>8.2f}", i + 1, first.balls[i].x(), first.balls[i].y());
    for (const Row& r : rows) out << fmt::format(" {:>16}", error_cell(r.score.errors_mm[i]));
    out << "\n";
  }
  // Both numbers of the map: stiffness at the true depth and Young's modulus (docs/measurement.md).
  out << fmt::format("{:<11} {:>16}", "strategy", "median_E_kPa");
  for (std::size_t i = 0; i < first.balls.size(); ++i)
    out << fmt::format(" {:>14}", fmt::format("ball{}_E_kPa", i + 1));
  out << "\n";
  for (const Row& r : rows) {
    out << fmt::format(
        "{:<11} {:>16}", r.name,
        std::isfinite(r.modulus.median_kpa) ? fmt::format("{:.1f}", r.modulus.median_kpa) : "-");
    for (const auto& ball : first.balls) {
      // The modulus peak nearest the ball, within 2 mm.
      std::string cell = "-";
      double best = 2.0;
      for (const field::Peak& p : r.modulus.peaks) {
        const double d = std::hypot(p.x_mm - ball.x(), p.y_mm - ball.y());
        if (d < best) {
          best = d;
          cell = fmt::format("{:.1f}", p.stiffness_n_per_mm);
        }
      }
      out << fmt::format(" {:>14}", cell);
    }
    out << "\n";
  }
}

int run_compare(const CompareOptions& opt, CommandContext& ctx) {
  const std::vector<std::string> strategies = parse_strategies(opt.strategies);
  const scan::ScanConfig config = scan::load_scan_config(opt.config_path);
  // A sample registered with `palpate register` (a turned or curved sample's region is the
  // sample's) and calibrations live in the database the scans go to: a scratch one has none.
  const scan::CalibrationConfig& chosen = config.calibration;
  for (const auto& [key, choice] : {std::pair{"calibration.registration", chosen.registration},
                                    std::pair{"calibration.kinematics", chosen.kinematics},
                                    std::pair{"calibration.loadcells", chosen.loadcells}}) {
    if (choice.selected() && opt.db_path.empty())
      throw core::ConfigError(key,
                              "chooses a stored record: give --db with the database that holds it "
                              "(for a registration, the one `palpate register --db` wrote)");
  }
  // Checked before anything runs, so that a bad [adaptive] table, real devices or a record the
  // database lacks exit 2.
  (void)compare::simulated_variant(config, scan::Strategy::kAdaptive, opt.db_path);

  std::optional<ScratchDirectory> scratch;
  std::filesystem::path db_path = opt.db_path;
  if (db_path.empty()) {
    scratch.emplace();
    db_path = scratch->path() / "compare.db";
  }
  std::vector<Row> rows;
  try {
    for (const std::string& name : strategies) {
      if (name == "raster")
        rows.push_back(row_of(compare::run_simulated_strategy(config, scan::Strategy::kRaster, db_path)));
      else if (name == "adaptive")
        rows.push_back(row_of(compare::run_simulated_strategy(config, scan::Strategy::kAdaptive, db_path)));
      else
        rows.push_back(row_of(compare::run_simulated_continuous(config, db_path)));
    }
  } catch (const std::runtime_error& e) {
    ctx.err << "palpate: compare: " << e.what() << "\n";
    return kExitDevice;
  }
  if (opt.json) {
    nlohmann::json j{{"config", opt.config_path}};
    for (const Row& r : rows) j[r.name] = r.json;
    ctx.out << j.dump(2) << "\n";
  } else {
    print_table(rows, ctx.out);
  }
  return kExitOk;
}

}  // namespace

void register_compare_command(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Scan strategies on the same simulated phantom: probes or samples, duration, peaks, location errors");
  cmd->add_option("--config", opt->config_path, "Scan configuration with a [simulator] phantom (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--db", opt->db_path, "Keep both scans in this database (default: a scratch one, removed)")
      ->check(database_path_check());
  cmd->add_option("--strategies", opt->strategies,
                  "Comma-separated, in order: raster, adaptive, continuous (the first is the reference)")
      ->capture_default_str();
  cmd->add_flag("--json", opt->json, "One JSON object with a key per strategy");
  cmd->callback([opt, &ctx]() { ctx.exit_code = run_compare(*opt, ctx); });
}

}  // namespace palp::cli

// `palpate compare --config FILE [--json]`: raster against adaptive on the same simulated phantom.
// Both scans run through the ordinary session on the in-process simulator with an instant clock,
// into a scratch database (or --db FILE to keep them); each map's peaks are scored against the
// simulator's ball centres (mapping/compare.hpp).

#include <cmath>
#include <filesystem>
#include <optional>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "palp/mapping/scan/compare.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"

namespace palp::app {
namespace {

struct CompareOptions {
  std::string config_path;
  std::string db_path;  // empty: a scratch database, removed afterwards
  bool json = false;
};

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

void print_table(const mapping::StrategyRun& raster, const mapping::StrategyRun& adaptive,
                 std::ostream& out) {
  out << fmt::format("{:<9} {:>7} {:>10} {:>11} {:>6} {:>6} {:>7} {:>6} {:>13}\n", "strategy", "probes",
                     "duration", "duration_s", "peaks", "found", "missed", "false", "max_error_mm");
  for (const auto* r : {&raster, &adaptive}) {
    out << fmt::format("{:<9} {:>7} {:>10} {:>11.1f} {:>6} {:>6} {:>7} {:>6} {:>13.2f}\n",
                       mapping::to_string(r->strategy), r->probes, hms(r->duration_s), r->duration_s,
                       r->score.peaks_found, r->score.found, r->score.missed, r->score.false_peaks,
                       r->score.max_error_mm);
  }
  out << fmt::format("adaptive/raster: {:.1f}% of the probes, {:.1f}% of the time\n",
                     100.0 * adaptive.probes / std::max(1, raster.probes),
                     raster.duration_s > 0.0 ? 100.0 * adaptive.duration_s / raster.duration_s : 0.0);
  out << fmt::format("{:<5} {:>8} {:>8} {:>16} {:>18}\n", "ball", "x_mm", "y_mm", "raster_error_mm",
                     "adaptive_error_mm");
  for (std::size_t i = 0; i < raster.balls_stage_xy_mm.size(); ++i) {
    out << fmt::format("{:<5} {:>8.2f} {:>8.2f} {:>16} {:>18}\n", i + 1, raster.balls_stage_xy_mm[i].x(),
                       raster.balls_stage_xy_mm[i].y(), error_cell(raster.score.errors_mm[i]),
                       error_cell(adaptive.score.errors_mm[i]));
  }
}

int run_compare(const CompareOptions& opt, CommandContext& ctx) {
  const mapping::ScanConfig config = mapping::load_scan_config(opt.config_path);
  // Checked before anything runs, so that a bad [adaptive] table or real devices exit 2.
  (void)mapping::simulated_variant(config, mapping::Strategy::kAdaptive);

  std::optional<ScratchDirectory> scratch;
  std::filesystem::path db_path = opt.db_path;
  if (db_path.empty()) {
    scratch.emplace();
    db_path = scratch->path() / "compare.db";
  }
  std::optional<mapping::StrategyRun> raster, adaptive;
  {
    storage::Database db = storage::Database::open(db_path);
    storage::Repository repo(db);
    try {
      raster = mapping::run_simulated_strategy(config, mapping::Strategy::kRaster, repo);
      adaptive = mapping::run_simulated_strategy(config, mapping::Strategy::kAdaptive, repo);
    } catch (const std::runtime_error& e) {
      ctx.err << "palpate: compare: " << e.what() << "\n";
      return kExitDevice;
    }
  }
  if (opt.json) {
    ctx.out << nlohmann::json{{"config", opt.config_path},
                              {"raster", mapping::to_json(*raster)},
                              {"adaptive", mapping::to_json(*adaptive)}}
                   .dump(2)
            << "\n";
  } else {
    print_table(*raster, *adaptive, ctx.out);
  }
  return kExitOk;
}

}  // namespace

void register_compare_command(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Raster against adaptive on the same simulated phantom: probes, duration, peaks, location errors");
  cmd->add_option("--config", opt->config_path, "Scan configuration with a [simulator] phantom (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--db", opt->db_path, "Keep both scans in this database (default: a scratch one, removed)")
      ->check(database_path_check());
  cmd->add_flag("--json", opt->json, "One JSON object with keys raster and adaptive");
  cmd->callback([opt, &ctx]() { ctx.exit_code = run_compare(*opt, ctx); });
}

}  // namespace palp::app

// Scan-session commands: plan (no device), scans, show, export (the database).
// The `scan` command itself (probe cycle, resume) lives in cmd_scan_run.cpp.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "database_command.hpp"
#include "palp/mapping/field/peak_json.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/continuous_scan.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::app {

namespace {

using nlohmann::json;
using storage::SampleRecord;

// A scan named by its numeric id or its UUID.
storage::ScanRecord find_scan(storage::Repository& repo, const std::string& id, const std::string& db) {
  const bool numeric =
      !id.empty() && std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c); });
  std::optional<storage::ScanRecord> scan;
  if (numeric && id.size() < 19) {
    scan = repo.get_scan(std::stoll(id));
  } else {
    scan = repo.find_scan_by_uuid(id);
  }
  if (!scan) throw UsageError(fmt::format("ID: no scan '{}' in {}", id, db));
  scan->status = storage::live_status(db, *scan);
  return *scan;
}

std::string format_duration(double seconds) {
  const auto total = static_cast<long long>(std::llround(seconds));
  const long long h = total / 3600;
  const long long m = (total % 3600) / 60;
  const long long s = total % 60;
  if (h > 0) return fmt::format("{}h {:02}m {:02}s", h, m, s);
  if (m > 0) return fmt::format("{}m {:02}s", m, s);
  return fmt::format("{:.1f} s", seconds);
}

// ---------------------------------------------------------------------------- plan

void print_plan(CommandContext& ctx, const std::string& path, const scan::ScanConfig& cfg,
                const scan::ScanPlan& plan, bool as_json) {
  const auto& d = plan.duration;
  std::optional<scan::ContinuousEstimate> sliding;
  if (cfg.scan.strategy == scan::Strategy::kContinuous)
    sliding = scan::estimate_continuous(cfg, scan::choose_probing_configuration(cfg));
  if (as_json) {
    json j = scan::plan_json(cfg, plan);
    j["config"] = path;
    if (sliding) {
      j["continuous"] = {{"lattice_points", sliding->lattice_points},
                         {"lines", sliding->lines},
                         {"row_axis", field::to_string(sliding->axis)},
                         {"registration_s", sliding->registration_s},
                         {"sliding_s", sliding->sliding_s},
                         {"line_changes_s", sliding->line_changes_s},
                         {"tare_s", sliding->tare_s},
                         {"estimated_seconds", sliding->total_s}};
      j["estimated_seconds"] = sliding->total_s;
    }
    ctx.out << j.dump() << "\n";
    return;
  }
  ctx.out << fmt::format("plan of {} ({}, {})\n", path, scan::to_string(cfg.scan.strategy),
                         cfg.devices.simulated ? "in-process simulator" : "real devices");
  ctx.out << fmt::format("  grid       {} x {} = {} at {:g} mm, serpentine rows along x\n", plan.nx, plan.ny,
                         counted(static_cast<long long>(plan.points.size()), "point"), plan.step_mm);
  ctx.out << fmt::format(
      "  region     x {:g} .. {:g} mm, y {:g} .. {:g} mm ({})\n", plan.bounds.x_min_mm, plan.bounds.x_max_mm,
      plan.bounds.y_min_mm, plan.bounds.y_max_mm,
      cfg.calibration.registration.selected() ? "sample, through the registration" : "stage");
  ctx.out << fmt::format("  probe      depth {:g} mm, clearance {:g} mm, {}, tare {} ({})\n",
                         cfg.probe.depth_mm, cfg.probe.clearance_mm, counted(cfg.probe.readings, "reading"),
                         scan::to_string(cfg.tare.policy), counted(plan.tares, "tare"));
  if (sliding) {
    ctx.out << fmt::format("  sliding    {} along {} at {:g} mm/s, registration on {}\n",
                           counted(sliding->lines, "line"), field::to_string(sliding->axis),
                           cfg.continuous.speed_mm_per_s, counted(sliding->lattice_points, "lattice point"));
    ctx.out << fmt::format("  estimate   {} (a raster would take {})\n", format_duration(sliding->total_s),
                           format_duration(d.total_s));
    ctx.out << fmt::format(
        "             registration {:.0f} s, sliding {:.0f} s, line changes {:.0f} s, tare {:.0f} s\n",
        sliding->registration_s, sliding->sliding_s, sliding->line_changes_s, sliding->tare_s);
    return;
  }
  ctx.out << fmt::format("  estimate   {} ({:.2f} s per point)\n", format_duration(d.total_s), d.per_point_s);
  ctx.out << fmt::format(
      "             lateral {:.0f} s, search {:.0f} s, indent {:.0f} s, retract {:.0f} s, "
      "tare {:.0f} s\n",
      d.lateral_s, d.search_s, d.indent_s, d.retract_s, d.tare_s);
}

void register_plan(CLI::App& app, CommandContext& ctx) {
  struct Options {
    std::string config;
    bool json = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("plan",
                                     "Print the grid, bounding box and estimated duration of a scan "
                                     "configuration (touches no device)");
  cmd->add_option("--config", opts->config, "scan configuration (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", opts->json, "print one JSON object");
  cmd->callback([opts, &ctx] {
    const scan::ScanConfig cfg = scan::load_scan_config(opts->config);  // ConfigError: exit 2
    print_plan(ctx, opts->config, cfg, scan::plan_scan(cfg), opts->json);
  });
}

// --------------------------------------------------------------------------- scans

// "kinematics 3, loadcells -": the calibration records a scan ran with.
std::string calibration_ids_text(const storage::ScanRecord& s) {
  const auto id = [](const std::optional<std::int64_t>& v) {
    return v ? std::to_string(*v) : std::string("-");
  };
  return fmt::format("kinematics {}, loadcells {}, registration {}", id(s.kinematics_calibration_id),
                     id(s.loadcells_calibration_id), id(s.registration_calibration_id));
}

void register_scans(CLI::App& app, CommandContext& ctx) {
  struct Options {
    std::string db = kDefaultDb;
    bool json = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("scans", "List the scans in a database, newest first");
  cmd->add_option("--db", opts->db, "scan database")->capture_default_str()->check(database_path_check());
  cmd->add_flag("--json", opts->json, "print one JSON object");
  cmd->callback([opts, &ctx] {
    run_guarded(ctx, [&] {
      storage::Database db = open_for_reading(opts->db);
      storage::Repository repo(db);
      auto scans = repo.list_scans();
      for (auto& l : scans) l.scan.status = storage::live_status(opts->db, l.scan);
      if (opts->json) {
        json list = json::array();
        for (const auto& l : scans) {
          json j = scan::scan_json(l.scan);
          j["samples"] = l.sample_count;
          j["readings"] = l.reading_count;
          list.push_back(std::move(j));
        }
        ctx.out << json{{"database", opts->db}, {"scans", list}}.dump() << "\n";
        return;
      }
      if (scans.empty()) {
        ctx.out << fmt::format("no scans in {}\n", opts->db);
        return;
      }
      ctx.out << fmt::format("{:>4}  {:<8}  {:<11}  {:<24}  {:>11}  {:<8}  {}\n", "ID", "UUID", "STATUS",
                             "STARTED", "SAMPLES", "STRATEGY", "SAMPLE");
      for (const auto& l : scans) {
        ctx.out << fmt::format("{:>4}  {:<8}  {:<11}  {:<24}  {:>11}  {:<8}  {}\n", l.scan.id,
                               l.scan.uuid.substr(0, 8), storage::to_string(l.scan.status), l.scan.started_at,
                               l.reading_count > 0
                                   ? fmt::format("{} rd", l.reading_count)
                                   : fmt::format("{}/{}", l.sample_count, l.scan.planned_points),
                               l.scan.strategy, l.scan.sample_name);
      }
    });
  });
}

// ---------------------------------------------------------------------------- show

struct SampleSummary {
  std::size_t valid = 0;    // finite stiffness and no flag
  std::size_t flagged = 0;  // any flag
  double min = NAN;
  double median = NAN;
  double max = NAN;
  std::vector<std::pair<std::string, std::size_t>> flag_counts;  // per flag, in bit order
};

SampleSummary summarize(const std::vector<SampleRecord>& samples) {
  SampleSummary s;
  std::vector<double> k;
  for (const auto& name : storage::sample_flags::kNames) s.flag_counts.emplace_back(name, 0);
  for (const auto& r : samples) {
    if (r.flags != 0) ++s.flagged;
    for (std::size_t bit = 0; bit < s.flag_counts.size(); ++bit) {
      if (r.flags & (1u << bit)) ++s.flag_counts[bit].second;
    }
    if (r.flags == 0 && std::isfinite(r.stiffness_n_per_mm)) k.push_back(r.stiffness_n_per_mm);
  }
  s.valid = k.size();
  if (!k.empty()) {
    std::sort(k.begin(), k.end());
    s.min = k.front();
    s.max = k.back();
    const std::size_t mid = k.size() / 2;
    s.median = k.size() % 2 == 1 ? k[mid] : 0.5 * (k[mid - 1] + k[mid]);
  }
  return s;
}

void register_show(CLI::App& app, CommandContext& ctx) {
  struct Options {
    std::string id;
    std::string db = kDefaultDb;
    bool json = false;
    bool config_text = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("show",
                                     "Show one scan: its record, sample count, stiffness summary, maps "
                                     "and peaks");
  cmd->add_option("ID", opts->id, "scan id or UUID")->required();
  cmd->add_option("--db", opts->db, "scan database")->capture_default_str()->check(database_path_check());
  cmd->add_flag("--json", opts->json, "print one JSON object");
  cmd->add_flag("--config-text", opts->config_text, "print only the configuration the scan ran with");
  cmd->callback([opts, &ctx] {
    run_guarded(ctx, [&] {
      storage::Database db = open_for_reading(opts->db);
      storage::Repository repo(db);
      const storage::ScanRecord scan = find_scan(repo, opts->id, opts->db);
      if (opts->config_text) {
        ctx.out << scan.config_text;
        if (!scan.config_text.empty() && scan.config_text.back() != '\n') ctx.out << "\n";
        return;
      }
      const auto samples = repo.list_samples(scan.id);
      const SampleSummary sum = summarize(samples);
      const auto maps = repo.list_maps(scan.id);
      const auto lines = repo.list_lines(scan.id);
      std::int64_t readings = 0;
      std::size_t flagged_lines = 0;
      for (const auto& l : lines) {
        readings += l.reading_count;
        flagged_lines += l.flags != 0 ? 1 : 0;
      }
      if (opts->json) {
        json flags = json::object();
        for (const auto& [name, n] : sum.flag_counts) flags[name] = n;
        json map_list = json::array();
        for (const auto& m : maps) {
          json peaks = json::array();
          for (const auto& p : repo.list_peaks(m.id)) {
            json peak = field::Peak{.x_mm = p.x_mm,
                                    .y_mm = p.y_mm,
                                    .stiffness_n_per_mm = p.stiffness_n_per_mm,
                                    .prominence_n_per_mm = p.prominence_n_per_mm,
                                    .area_mm2 = p.area_mm2,
                                    .diameter_mm = p.diameter_mm};
            peak["rank"] = p.rank;
            peaks.push_back(std::move(peak));
          }
          map_list.push_back({{"id", m.id},
                              {"kind", m.kind},
                              {"resolution_mm", m.resolution_mm},
                              {"image", m.image_path},
                              {"grid_csv", m.grid_csv_path},
                              {"grid_raw", m.grid_raw_path},
                              {"created_at", m.created_at},
                              {"peaks", peaks}});
        }
        json j = {{"scan", scan::scan_json(scan)},
                  {"samples", samples.size()},
                  {"lines", lines.size()},
                  {"flagged_lines", flagged_lines},
                  {"readings", readings},
                  {"summary",
                   {{"valid_samples", sum.valid},
                    {"flagged_samples", sum.flagged},
                    {"stiffness_n_per_mm",
                     {{"min", scan::number_or_null(sum.min)},
                      {"median", scan::number_or_null(sum.median)},
                      {"max", scan::number_or_null(sum.max)}}},
                    {"flags", flags}}},
                  {"maps", map_list}};
        ctx.out << j.dump() << "\n";
        return;
      }
      ctx.out << fmt::format("scan {} ({})\n", scan.id, scan.uuid);
      ctx.out << fmt::format("  status      {}\n", storage::to_string(scan.status));
      ctx.out << fmt::format("  sample      {}\n", scan.sample_name);
      ctx.out << fmt::format("  operator    {}\n", scan.operator_name);
      if (!scan.notes.empty()) ctx.out << fmt::format("  notes       {}\n", scan.notes);
      ctx.out << fmt::format("  started     {}\n", scan.started_at);
      ctx.out << fmt::format("  finished    {}\n", scan.finished_at.empty() ? "-" : scan.finished_at);
      ctx.out << fmt::format("  strategy    {}\n", scan.strategy);
      if (lines.empty()) {
        ctx.out << fmt::format("  samples     {} of {} planned ({} valid, {} flagged)\n", samples.size(),
                               scan.planned_points, sum.valid, sum.flagged);
      } else {
        ctx.out << fmt::format("  lines       {} slid along {} ({} flagged), {} readings\n", lines.size(),
                               lines.front().axis, flagged_lines, readings);
      }
      if (sum.valid > 0) {
        ctx.out << fmt::format("  stiffness   min {:.4f}  median {:.4f}  max {:.4f} N/mm\n", sum.min,
                               sum.median, sum.max);
      }
      for (const auto& [name, n] : sum.flag_counts) {
        if (n > 0) ctx.out << fmt::format("  flag        {}: {}\n", name, n);
      }
      ctx.out << fmt::format("  config      {} (palpate {})\n", scan.config_hash, scan.software_version);
      ctx.out << fmt::format("  calibration {}\n", calibration_ids_text(scan));
      ctx.out << fmt::format("  coordinates {}\n", scan::coordinates_label(scan));
      for (const auto& m : maps) {
        ctx.out << fmt::format("  map {}       {} at {:g} mm: {}\n", m.id, m.kind, m.resolution_mm,
                               m.image_path);
        for (const auto& p : repo.list_peaks(m.id)) {
          ctx.out << fmt::format(
              "    peak {}    x {:.2f} mm, y {:.2f} mm, {:.4f} N/mm, prominence {:.4f} N/mm, "
              "diameter {:.2f} mm\n",
              p.rank, p.x_mm, p.y_mm, p.stiffness_n_per_mm, p.prominence_n_per_mm, p.diameter_mm);
        }
      }
    });
  });
}

// -------------------------------------------------------------------------- export

void register_export(CLI::App& app, CommandContext& ctx) {
  struct Options {
    std::string id;
    std::string format;
    std::string out;
    std::string db = kDefaultDb;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("export",
                                     "Write the samples of a scan (the readings of a continuous one) as "
                                     "CSV or JSON (units in the column names)");
  cmd->add_option("ID", opts->id, "scan id or UUID")->required();
  cmd->add_option("--format", opts->format, "csv or json")->required()->check(CLI::IsMember({"csv", "json"}));
  cmd->add_option("--out", opts->out, "output file (default: standard output)");
  cmd->add_option("--db", opts->db, "scan database")->capture_default_str()->check(database_path_check());
  cmd->callback([opts, &ctx] {
    run_guarded(ctx, [&] {
      storage::Database db = open_for_reading(opts->db);
      storage::Repository repo(db);
      const storage::ScanRecord scan = find_scan(repo, opts->id, opts->db);
      const bool continuous = scan.strategy == scan::to_string(scan::Strategy::kContinuous);
      const auto samples = continuous ? std::vector<storage::SampleRecord>{} : repo.list_samples(scan.id);
      const auto readings = continuous ? repo.list_readings(scan.id) : std::vector<storage::ReadingRecord>{};
      std::ofstream file;
      if (!opts->out.empty()) {
        file.open(opts->out, std::ios::binary | std::ios::trunc);
        if (!file) throw UsageError(fmt::format("--out: cannot write '{}'", opts->out));
      }
      std::ostream& out = opts->out.empty() ? ctx.out : file;
      if (continuous) {
        if (opts->format == "csv") {
          scan::write_readings_csv(out, readings);
        } else {
          scan::write_readings_json(out, scan, readings);
        }
      } else if (opts->format == "csv") {
        scan::write_samples_csv(out, samples);
      } else {
        scan::write_samples_json(out, scan, samples);
      }
      out.flush();
      if (!out) throw UsageError(fmt::format("--out: writing '{}' failed", opts->out));
      if (!opts->out.empty()) {
        ctx.err << fmt::format("wrote {} of scan {} to {}\n",
                               continuous ? counted(static_cast<long long>(readings.size()), "reading")
                                          : counted(static_cast<long long>(samples.size()), "sample"),
                               scan.id, opts->out);
      }
    });
  });
}

}  // namespace

void register_scan_commands(CLI::App& app, CommandContext& ctx) {
  register_plan(app, ctx);
  register_scans(app, ctx);
  register_show(app, ctx);
  register_export(app, ctx);
}

}  // namespace palp::app

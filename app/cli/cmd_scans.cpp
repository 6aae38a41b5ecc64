// `palpate scans` and `palpate show`: the scans in a database, and one scan's record, sample
// summary, maps and peaks.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "database_command.hpp"
#include "palp/mapping/field/peak_json.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "palp/mapping/scan/maps/stiffness_surface.hpp"
#include "palp/mapping/scan/plan/continuous_plan.hpp"
#include "palp/mapping/scan/probe/surface_registration.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using storage::SampleRecord;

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
    std::optional<std::string> rig;
    bool json = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("scans", "List the scans in a database, newest first");
  cmd->add_option("--db", opts->db, "scan database")->capture_default_str()->check(database_path_check());
  cmd->add_option("--rig", opts->rig, "only the scans this rig ran (its [scan] rig)");
  cmd->add_flag("--json", opts->json, "print one JSON object");
  cmd->callback([opts, &ctx] {
    run_guarded(ctx, [&] {
      storage::Database db = open_for_reading(opts->db);
      storage::Repository repo(db);
      auto scans = repo.list_scans(opts->rig);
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
        ctx.out << (opts->rig ? fmt::format("no scans of rig {} in {}\n", *opts->rig, opts->db)
                              : fmt::format("no scans in {}\n", opts->db));
        return;
      }
      ctx.out << fmt::format("{:>4}  {:<8}  {:<12}  {:<11}  {:<24}  {:>11}  {:<8}  {}\n", "ID", "UUID", "RIG",
                             "STATUS", "STARTED", "SAMPLES", "STRATEGY", "SAMPLE");
      for (const auto& l : scans) {
        ctx.out << fmt::format(
            "{:>4}  {:<8}  {:<12}  {:<11}  {:<24}  {:>11}  {:<8}  {}\n", l.scan.id, l.scan.uuid.substr(0, 8),
            l.scan.rig.empty() ? "-" : l.scan.rig, storage::to_string(l.scan.status), l.scan.started_at,
            l.reading_count > 0 ? fmt::format("{} rd", l.reading_count)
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

// A continuous scan's surface registration as stored: its lattice contacts refitted (the fit is
// deterministic) and how closely the surface goes through them; null without stored contacts.
json registration_json(storage::Repository& repo, const storage::ScanRecord& scan) {
  const auto records = repo.list_surface_contacts(scan.id);
  if (records.empty()) return nullptr;
  std::string contact = "threshold";
  std::optional<scan::ScanConfig> config;
  try {
    config = scan::parse_scan_config(scan.config_text, fmt::format("scan {}", scan.id));
    if (config->probe.method == scan::ProbeMethod::kCurve) contact = "fit";
  } catch (const std::exception&) {
    contact = "unknown";  // a config this build no longer reads: the contacts are still shown
  }
  json j = {{"lattice_points_stored", records.size()},
            {"contact", contact},
            {"contacts", nullptr},
            {"surface", nullptr},
            {"residual_rms_mm", nullptr},
            {"residual_max_mm", nullptr},
            {"contact_sigma_median_mm", nullptr},
            {"contact_sigma_max_mm", nullptr},
            {"residual_of",
             "the stored contact heights (stage Z, mm) to the surface refitted through them (thin-plate "
             "spline smoothed by cross-validation, or a plane for few points)"},
            {"contact_sigma_of", "the stated standard uncertainty of each contact fitted to its curve, mm"}};
  try {
    const scan::SurfaceRegistrationOptions options =
        config ? scan::continuous_options(*config).registration : scan::SurfaceRegistrationOptions{};
    const scan::SurfaceRegistration r =
        config ? scan::fit_registration(scan::lattice_of(records), 0.0, &config->region, &config->calibration,
                                        &options)
               : scan::fit_registration(scan::lattice_of(records), 0.0);
    const scan::RegistrationAccuracy a = scan::registration_accuracy(r);
    j["contacts"] = a.contacts;
    j["surface"] = field::to_string(r.surface.kind());
    j["residual_rms_mm"] = a.residual_rms_mm;
    j["residual_max_mm"] = a.residual_max_mm;
    if (a.contact_sigma_median_mm) j["contact_sigma_median_mm"] = *a.contact_sigma_median_mm;
    if (a.contact_sigma_max_mm) j["contact_sigma_max_mm"] = *a.contact_sigma_max_mm;
  } catch (const scan::SurfaceRegistrationFailed&) {
    // Too few contacts (a failed or partly stored registration): nothing to fit.
  }
  return j;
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
      const storage::ScanRecord scan = scan_by_id_or_uuid(repo, opts->id, opts->db);
      if (opts->config_text) {
        ctx.out << scan.config_text;
        if (!scan.config_text.empty() && scan.config_text.back() != '\n') ctx.out << "\n";
        return;
      }
      const auto samples = repo.list_samples(scan.id);
      const SampleSummary sum = summarize(samples);
      const std::optional<scan::ModulusRange> moduli = scan::measured_modulus_range(samples);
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
        json modulus = nullptr;
        if (moduli) {
          modulus = {{"image", nullptr},
                     {"min_kpa", moduli->min_kpa},
                     {"median_kpa", moduli->median_kpa},
                     {"max_kpa", moduli->max_kpa},
                     {"peaks", json::array()}};
        }
        for (const auto& m : maps) {
          json peaks = json::array();
          if (m.kind == "modulus" && !modulus.is_null()) {
            // The newest modulus map's image and peaks (their values are in kPa).
            modulus["image"] = m.image_path;
            modulus["peaks"] = json::array();
            for (const auto& p : repo.list_peaks(m.id)) {
              modulus["peaks"].push_back({{"rank", p.rank},
                                          {"x_mm", p.x_mm},
                                          {"y_mm", p.y_mm},
                                          {"modulus_kpa", p.stiffness_n_per_mm},
                                          {"prominence_kpa", p.prominence_n_per_mm},
                                          {"area_mm2", p.area_mm2},
                                          {"diameter_mm", p.diameter_mm}});
            }
          }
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
                  {"contact", scan::contact_kind(samples)},
                  {"modulus", modulus},
                  {"registration", registration_json(repo, scan)},
                  {"maps", map_list}};
        ctx.out << j.dump() << "\n";
        return;
      }
      ctx.out << fmt::format("scan {} ({})\n", scan.id, scan.uuid);
      ctx.out << fmt::format("  status      {}\n", storage::to_string(scan.status));
      ctx.out << fmt::format("  rig         {}\n",
                             scan.rig.empty() ? "- (stored before rigs were named)" : scan.rig);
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
      if (moduli) {
        ctx.out << fmt::format(
            "  modulus     min {:.1f}  median {:.1f}  max {:.1f} kPa (Hertz fit of each curve)\n",
            moduli->min_kpa, moduli->median_kpa, moduli->max_kpa);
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
        const bool kpa = m.kind == "modulus";
        for (const auto& p : repo.list_peaks(m.id)) {
          ctx.out << fmt::format(
              "    peak {}    x {:.2f} mm, y {:.2f} mm, {:.4f} {}, prominence {:.4f} {}, "
              "diameter {:.2f} mm\n",
              p.rank, p.x_mm, p.y_mm, p.stiffness_n_per_mm, kpa ? "kPa" : "N/mm", p.prominence_n_per_mm,
              kpa ? "kPa" : "N/mm", p.diameter_mm);
        }
      }
    });
  });
}

}  // namespace

void register_scans_commands(CLI::App& app, CommandContext& ctx) {
  register_scans(app, ctx);
  register_show(app, ctx);
}

}  // namespace palp::cli

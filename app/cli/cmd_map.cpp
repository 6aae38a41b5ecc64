// `palpate map ID`: the stiffness map of a stored scan (image, grid files, peaks stored with
// the scan), made by the same code as the end of `palpate scan` (palp/mapping/scan/maps/scan_map.hpp).

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "database_command.hpp"
#include "map_report.hpp"
#include "output_folder.hpp"
#include "palp/mapping/field/colormap.hpp"
#include "palp/mapping/field/peak_json.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::cli {
namespace {

// Finer than this the field (and the time to fit it) grows without showing anything new: the
// probe spacing is 1 mm and the tip is 3 mm wide.
constexpr double kFinestResolutionMm = 0.02;

struct MapCommandOptions {
  std::string id;
  std::string db = "palpate.db";
  std::string out;
  double resolution_mm = 0.1;
  std::string colormap = "viridis";
  bool json = false;
};

// Everything checkable without the database, so that a bad flag never opens it.
void check_flags(const MapCommandOptions& o) {
  if (!std::isfinite(o.resolution_mm) || o.resolution_mm < kFinestResolutionMm) {
    throw UsageError(fmt::format("--resolution-mm: must be at least {:g} mm, got {:g}", kFinestResolutionMm,
                                 o.resolution_mm));
  }
  try {
    (void)field::parse_colormap(o.colormap);
  } catch (const std::invalid_argument&) {
    throw UsageError(fmt::format("--colormap: unknown colormap '{}' (choose one of {})", o.colormap,
                                 field::colormap_choices()));
  }
  if (!o.out.empty()) {
    const std::filesystem::path out(o.out);
    if (out.extension() != ".png") throw UsageError(fmt::format("--out: '{}' must name a .png file", o.out));
    check_output_file("--out", out);
  }
}

// A scan named by its numeric id or its UUID.
storage::ScanRecord find_scan(storage::Repository& repo, const std::string& id, const std::string& db) {
  const bool numeric =
      !id.empty() && id.size() < 19 &&
      std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  const std::optional<storage::ScanRecord> scan =
      numeric ? repo.get_scan(std::stoll(id)) : repo.find_scan_by_uuid(id);
  if (!scan) throw UsageError(fmt::format("ID: no scan '{}' in {}", id, db));
  return *scan;
}

nlohmann::json report_json(const storage::ScanRecord& scan, const scan::MapReport& report) {
  nlohmann::json files = nlohmann::json::array();
  for (const auto& f : report.data_files) files.push_back(f.string());
  nlohmann::json j = {{"scan_id", scan.id},
                      {"map_id", report.map_id},
                      {"image", report.image.string()},
                      {"data_files", files},
                      {"peaks", report.peaks}};
  if (!report.posterior_std_image.empty()) j["posterior_std_image"] = report.posterior_std_image.string();
  if (!report.friction_ratio_image.empty()) j["friction_ratio_image"] = report.friction_ratio_image.string();
  j["contact"] = report.contact;
  j["modulus"] = report.modulus ? scan::modulus_json(*report.modulus) : nlohmann::json(nullptr);
  if (!report.contact_image.empty()) j["contact_image"] = report.contact_image.string();
  return j;
}

storage::Database open_database(const std::string& path, storage::OpenOptions::Mode mode) {
  storage::OpenOptions open;
  open.mode = mode;
  try {
    return storage::Database::open(path, open);
  } catch (const storage::StorageError& e) {
    if (e.kind() == storage::StorageError::Kind::kNotFound)
      throw UsageError(fmt::format("--db: {}", e.what()));
    throw;  // not ours, newer, corrupt, locked, read-only: exit 4 (command_context.cpp)
  }
}

void run_map(const MapCommandOptions& o, CommandContext& ctx) {
  check_flags(o);
  // The scan is looked up by reading only, so that a bad ID (an empty file has no scan) writes
  // nothing; the map is then stored through a connection that may write.
  storage::ScanRecord scan;
  {
    storage::Database reader = open_database(o.db, storage::OpenOptions::Mode::kRead);
    storage::Repository repo(reader);
    scan = find_scan(repo, o.id, o.db);
    if (repo.count_samples(scan.id) == 0 && repo.count_readings(scan.id) == 0)
      throw UsageError(fmt::format("ID: scan {} has no samples to map", scan.id));
  }
  const scan::ScanConfig config = scan::parse_scan_config(scan.config_text, fmt::format("scan {}", scan.id));
  if (o.resolution_mm > config.region.step_mm) {
    throw UsageError(fmt::format("--resolution-mm: must not exceed the scan's {:g} mm grid step, got {:g}",
                                 config.region.step_mm, o.resolution_mm));
  }
  if (scan::map_value_count(config.region, o.resolution_mm) > static_cast<double>(scan::kMaxMapValues)) {
    throw UsageError(
        fmt::format("--resolution-mm: the map of scan {} at {:g} mm would have {:.0f} values, more "
                    "than the {} a map may have; use {:g} mm or coarser",
                    scan.id, o.resolution_mm, scan::map_value_count(config.region, o.resolution_mm),
                    scan::kMaxMapValues, scan::finest_map_resolution_mm(config.region)));
  }
  storage::Database db = open_database(o.db, storage::OpenOptions::Mode::kExisting);
  storage::Repository repo(db);

  scan::MapRequest request;
  request.scan_id = scan.id;
  request.image = o.out;
  request.default_directory = folder_beside(o.db);
  request.resolution_mm = o.resolution_mm;
  request.colormap = o.colormap;
  scan::MapReport report;
  try {
    report = scan::make_scan_map(repo, request);
  } catch (const storage::StorageError&) {
    throw;
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const scan::NothingToMapError&) {
    throw;
  } catch (const std::runtime_error& e) {
    // An image or grid file that cannot be written (a full disk, a read-only folder).
    ctx.err << "palpate: " << e.what() << "\n";
    ctx.exit_code = kExitStorage;
    return;
  }
  if (o.json) {
    ctx.out << report_json(scan, report).dump() << "\n";
  } else {
    print_map_report(report, ctx.out);
  }
}

}  // namespace

void register_map_command(CLI::App& app, CommandContext& ctx) {
  auto o = std::make_shared<MapCommandOptions>();
  CLI::App* cmd = app.add_subcommand("map",
                                     "Make the stiffness map of a stored scan: PNG image, grid files (CSV, "
                                     "float32), peaks stored with the scan");
  cmd->add_option("ID", o->id, "scan id or UUID")->required();
  cmd->add_option("--db", o->db, "scan database")->capture_default_str()->check(database_path_check());
  cmd->add_option("--out", o->out,
                  "image path (.png; default: scan_<ID>.png beside the database); the grid files "
                  "take its name with _map.csv, _grid.csv, _map.f32");
  cmd->add_option("--resolution-mm", o->resolution_mm, "spline evaluation step (mm)")->capture_default_str();
  cmd->add_option("--colormap", o->colormap, "colormap: " + field::colormap_choices())->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON object: image, data files and peaks (strongest first)");
  cmd->callback([o, &ctx] { run_map(*o, ctx); });
}

}  // namespace palp::cli

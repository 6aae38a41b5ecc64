// `palpate scan`: the product's main job. Opens the devices a config names (or the
// in-process simulator), records a scan in the database, probes every grid point, and
// makes the stiffness map at the end.

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "commands.hpp"
#include "map_report.hpp"
#include "output_folder.hpp"
#include "palp/mapping/scan/calibration_records.hpp"
#include "palp/mapping/scan/continuous_session.hpp"
#include "palp/mapping/scan/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/scan_run.hpp"
#include "palp/mapping/scan/scan_session.hpp"
#include "palp/mapping/scan/scan_start.hpp"
#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "scan_progress.hpp"
#include "scan_run_guards.hpp"
#include "stop_signals.hpp"

namespace palp::cli {
namespace {

struct ScanOptions {
  std::string config_path;
  std::optional<std::int64_t> resume_id;
  std::string db_path = "palpate.db";
  bool no_map = false;
  std::string map_out;
  bool quiet = false;
  // With --resume: the devices' URIs now (see DeviceUris).
  std::optional<std::string> stage_uri;
  std::optional<std::string> actuators_uri;
  std::optional<std::string> loadcells_uri;
};

int run_scan(const ScanOptions& opt, CommandContext& ctx) {
  // Everything that can be wrong with the input is checked before a device or the
  // database is touched: nothing is written for a bad config.
  std::optional<storage::Database> db;
  std::optional<storage::Repository> repo;
  std::int64_t scan_id = 0;
  std::optional<mapping::ScanConfig> config;
  if (!opt.no_map && !opt.map_out.empty()) check_output_file("--map-out", opt.map_out);
  std::optional<storage::ScanRunLock> run_lock;
  std::vector<std::string> device_changes;
  std::optional<storage::ScanRecord> resumed;
  if (opt.resume_id) {
    // Looked up by reading only: a scan that is not there (an empty file has none) writes nothing.
    bool has_map = false;
    const auto scan = [&] {
      storage::Database reader = storage::Database::open(opt.db_path, {storage::OpenOptions::Mode::kRead});
      storage::Repository lookup(reader);
      auto found = lookup.get_scan(*opt.resume_id);
      if (found) has_map = !lookup.list_maps(found->id).empty();
      return found;
    }();
    if (!scan) throw UsageError(fmt::format("--resume: no scan {} in {}", *opt.resume_id, opt.db_path));
    if (scan->status == storage::ScanStatus::kComplete) {
      if (!has_map) {
        throw UsageError(
            fmt::format("--resume: scan {} is already complete; make its map with: palpate map {} --db {}",
                        scan->id, scan->id, opt.db_path));
      }
      throw UsageError(fmt::format("--resume: scan {} is already complete", *opt.resume_id));
    }
    db.emplace(storage::Database::open(opt.db_path, {storage::OpenOptions::Mode::kExisting}));
    repo.emplace(*db);
    config.emplace(mapping::parse_scan_config(scan->config_text, fmt::format("scan {}", scan->id)));
    {
      // The calibrations it started with, whatever is latest now.
      storage::CalibrationRepository calibrations(*db);
      mapping::apply_stored_calibrations(*config, calibrations, scan->kinematics_calibration_id,
                                         scan->loadcells_calibration_id, scan->registration_calibration_id,
                                         opt.db_path);
    }
    scan_id = scan->id;
    device_changes = move_devices(config->devices, {opt.stage_uri, opt.actuators_uri, opt.loadcells_uri});
    run_lock.emplace(take_run_lock(opt.db_path, scan_id));
    resumed = *scan;
  } else {
    config.emplace(mapping::load_scan_config(opt.config_path));
    // Looked up by reading only, before any device or write: a missing record is a config error.
    mapping::apply_calibrations_from_file(*config, opt.db_path);
  }
  const mapping::ScanStart start = mapping::prepare_scan(*config);
  mapping::ProbeSequence& sequence = *start.sequence;

  // A database on a read-only medium is refused before any device is touched.
  if (!db) storage::Database::check_writable(opt.db_path);
  if (!config->devices.named) {
    ctx.err << "palpate: no devices configured: using the built-in simulator\n";
  } else if (config->devices.all_simulated()) {
    ctx.err << "palpate: using the built-in simulator\n";
  }
  auto opened = mapping::open_rig(*config, nullptr, mapping::stage_open_options(opt.resume_id.has_value()));
  if (!opened) {
    ctx.err << "palpate: " << opened.error().describe() << "\n";
    const auto kind = opened.error().kind;
    const bool unhomed = kind == devices::DeviceErrorKind::kAlarm ||
                         kind == devices::DeviceErrorKind::kDeviceError ||
                         kind == devices::DeviceErrorKind::kPositionLost;
    if (opt.resume_id && opened.error().device == "stage" && unhomed) {
      ctx.err << fmt::format(
          "palpate: the stage lost its position and could not be homed: home it "
          "(palpate stage home --stage {}), then resume\n",
          config->devices.stage);
    }
    if (repo) repo->log_event(scan_id, storage::EventLevel::kError, "device", opened.error().describe());
    return kExitDevice;
  }
  // Recorded once the devices are open: a resume refused at them (in use, unreachable) took
  // over nothing and moved no device.
  if (resumed) mapping::record_resume(*repo, *resumed, device_changes);

  if (!db) {
    db.emplace(storage::Database::open(opt.db_path));
    repo.emplace(*db);
    scan_id = mapping::record_new_scan(*repo, *config, sequence, PALP_VERSION);
    run_lock.emplace(take_run_lock(opt.db_path, scan_id));
  }
  ctx.out << fmt::format("scan {} {} ({}, {})", scan_id, opt.resume_id ? "resumed" : "started",
                         counted(sequence.planned_points(), "point"),
                         mapping::to_string(config->scan.strategy))
          << std::endl;

  ProgressReporter progress(ctx.err, isatty(STDERR_FILENO) == 1);
  const auto on_progress = [&](const mapping::ScanProgress& p) {
    if (!opt.quiet) progress.update(p);
  };
  const bool continuous = config->scan.strategy == mapping::Strategy::kContinuous;
  mapping::ScanResult result;
  try {
    StopSignalScope signals;
    if (continuous) {
      mapping::ContinuousSession session(*config, opened->rig(), *repo, scan_id);
      result = session.run(start.psi, StopSignalScope::requested(), on_progress);
    } else {
      mapping::ScanSession session(*config, opened->rig(), *repo, scan_id);
      result = session.run(sequence, start.psi, StopSignalScope::requested(), on_progress);
    }
  } catch (const storage::StorageError& e) {
    progress.finish();
    return storage_failure(e, *repo, scan_id, opt.db_path, ctx);
  }
  progress.finish();

  const auto status = repo->get_scan(scan_id)->status;
  if (continuous) {
    ctx.out << fmt::format("scan {} {}: {}, {} slid this run, physical duration {:.1f} s", scan_id,
                           storage::to_string(status), counted(result.total_samples, "reading"),
                           counted(result.probed_this_run, "line"), result.physical_duration_s)
            << std::endl;
  } else {
    ctx.out << fmt::format("scan {} {}: {}, {} this run, physical duration {:.1f} s", scan_id,
                           storage::to_string(status), counted(result.total_samples, "sample"),
                           result.probed_this_run, result.physical_duration_s)
            << std::endl;
  }
  // After the reason the run ended: a tip left in the sample is the operator's first concern.
  const auto tell_tip = [&] {
    if (!result.retract_error) return;
    ctx.err << fmt::format(
        "palpate: the retract failed ({}): the tip may still be on the sample; check the stage and "
        "free the tip before resuming\n",
        result.retract_error->describe());
  };
  switch (result.end) {
    case mapping::ScanEnd::kComplete: break;
    case mapping::ScanEnd::kInterrupted:
      tell_tip();
      ctx.err << fmt::format(
          "palpate: scan {} interrupted; continue with: palpate scan --resume {} --db {}\n", scan_id, scan_id,
          opt.db_path);
      return kExitInterrupted;
    case mapping::ScanEnd::kDeviceFailure:
      ctx.err << "palpate: " << result.error->describe() << "\n";
      tell_tip();
      ctx.err << fmt::format(
          "palpate: scan {} interrupted; continue with: palpate scan --resume {} --db {}\n", scan_id, scan_id,
          opt.db_path);
      return kExitDevice;
    case mapping::ScanEnd::kNoSurface:
      tell_tip();
      ctx.err << fmt::format("palpate: scan {} failed: {}\n", scan_id, result.failure);
      return kExitFailure;
    case mapping::ScanEnd::kSafetyAbort:
      tell_tip();
      ctx.err << fmt::format("palpate: scan {} failed: force above the safety limit ({} g)\n", scan_id,
                             config->probe.safety_force_limit_g);
      return kExitFailure;
  }

  // Without the map too, a scan that found no contact anywhere failed (exit 1, command_context.cpp).
  if (opt.no_map) mapping::require_something_to_map(*repo, scan_id);
  if (!opt.no_map) {
    mapping::MapRequest request;
    request.scan_id = scan_id;
    request.default_directory = std::filesystem::absolute(opt.db_path).parent_path();
    if (!opt.map_out.empty()) request.image = opt.map_out;
    if (mapping::map_value_count(config->region, request.resolution_mm) >
        static_cast<double>(mapping::kMaxMapValues)) {
      // Making it would exhaust the memory after the scan is safely stored.
      ctx.err << fmt::format(
          "palpate: scan {} is complete, but its map at {:g} mm would have more than {} values; "
          "make it with: palpate map {} --db {} --resolution-mm {:g}\n",
          scan_id, request.resolution_mm, mapping::kMaxMapValues, scan_id, opt.db_path,
          mapping::finest_map_resolution_mm(config->region));
      return kExitStorage;
    }
    try {
      const mapping::MapReport report = mapping::make_scan_map(*repo, request);
      print_map_report(report, ctx.out);
    } catch (const mapping::NothingToMapError&) {
      throw;  // the scan found no contact anywhere: command_context.cpp says so, exit 1
    } catch (const std::runtime_error& e) {
      // A file that cannot be written (a full disk) or a map that cannot be stored: the scan
      // itself is stored and complete, and only its map is missing.
      std::string out;
      if (!opt.map_out.empty())
        out = " --out " + std::filesystem::path(opt.map_out).replace_extension(".png").string();
      ctx.err << "palpate: " << e.what() << "\n";
      ctx.err << fmt::format(
          "palpate: scan {} is complete, but its map was not made; make it with: palpate map {} "
          "--db {}{}\n",
          scan_id, scan_id, opt.db_path, out);
      return kExitStorage;
    }
  }
  return kExitOk;
}

}  // namespace

void register_scan_command(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<ScanOptions>();
  CLI::App* scan =
      app.add_subcommand("scan", "Run a scan: probe every grid point, store samples, make the map");
  auto* config =
      scan->add_option("--config", opt->config_path, "Scan configuration (TOML)")->check(CLI::ExistingFile);
  auto* resume =
      scan->add_option("--resume", opt->resume_id, "Continue the interrupted scan ID with its stored config");
  config->excludes(resume);
  scan->add_option("--db", opt->db_path, "Scan database (SQLite)")
      ->capture_default_str()
      ->check(database_path_check());
  scan->add_flag("--no-map", opt->no_map, "Do not make the stiffness map at the end");
  scan->add_option("--map-out", opt->map_out, "Map image path (default: scan_<ID>.png beside the database)");
  scan->add_flag("--quiet", opt->quiet, "No progress output");
  scan->add_option("--stage", opt->stage_uri, "With --resume: the stage's URI now, if it moved")
      ->needs(resume);
  scan->add_option("--actuators", opt->actuators_uri, "With --resume: the actuators' URI now, if they moved")
      ->needs(resume);
  scan->add_option("--loadcells", opt->loadcells_uri, "With --resume: the load cells' URI now, if they moved")
      ->needs(resume);
  scan->callback([opt, &ctx, config, resume]() {
    if (config->count() == 0 && resume->count() == 0)
      throw UsageError("scan: --config FILE or --resume ID is required");
    ctx.exit_code = run_scan(*opt, ctx);
  });
}

}  // namespace palp::cli

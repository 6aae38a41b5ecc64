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
#include "database_command.hpp"
#include "map_report.hpp"
#include "output_folder.hpp"
#include "palp/mapping/rig/device_uris.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/plan/calibration_choice.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/scan_lifecycle.hpp"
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
  // With --resume: the devices' URIs now (see rig::DeviceUris).
  std::optional<std::string> stage_uri;
  std::optional<std::string> actuators_uri;
  std::optional<std::string> loadcells_uri;
};

int run_scan(const ScanOptions& opt, CommandContext& ctx) {
  // Everything that can be wrong with the input is checked before a device or the
  // database is touched: nothing is written for a bad config.
  if (!opt.no_map && !opt.map_out.empty()) check_output_file("--map-out", opt.map_out);
  const auto refused = [&](const scan::ScanRefused& e) -> UsageError {
    if (e.reason() == scan::ScanRefused::Reason::kCompleteWithoutMap) {
      return UsageError(fmt::format("--resume: {}; make its map with: palpate map {} --db {}", e.what(),
                                    e.scan_id(), opt.db_path));
    }
    if (e.reason() == scan::ScanRefused::Reason::kBeingRun) return UsageError(e.what());
    return UsageError(fmt::format("--resume: {}", e.what()));
  };
  std::optional<scan::ScanLifecycle> life;
  try {
    if (opt.resume_id) {
      scan::ScanToResume stored = scan::find_scan_to_resume(opt.db_path, *opt.resume_id);
      std::vector<std::string> changes =
          rig::move_devices(stored.config.devices, {opt.stage_uri, opt.actuators_uri, opt.loadcells_uri});
      life.emplace(std::move(stored), std::move(changes), opt.db_path, PALP_VERSION);
    } else {
      scan::ScanConfig config = scan::load_scan_config(opt.config_path);
      // Looked up by reading only, before any device or write: a missing record is a config error.
      scan::apply_calibrations_from_file(config, opt.db_path);
      life.emplace(std::move(config), opt.db_path, PALP_VERSION);
    }
  } catch (const scan::ScanRefused& e) {
    throw refused(e);
  }
  const scan::ScanConfig& config = life->config();
  if (!config.devices.named) {
    ctx.err << "palpate: no devices configured: using the built-in simulator\n";
  } else if (config.devices.all_simulated()) {
    ctx.err << "palpate: using the built-in simulator\n";
  }
  std::optional<rig::OpenedRig> opened;
  devices::Expected<std::int64_t> begun = [&] {
    try {
      return life->begin(scan::open_rig_into(opened));
    } catch (const scan::ScanRefused& e) {
      throw refused(e);
    }
  }();
  if (!begun) {
    ctx.err << "palpate: " << begun.error().describe() << "\n";
    const auto kind = begun.error().kind;
    const bool unhomed = kind == devices::DeviceErrorKind::kAlarm ||
                         kind == devices::DeviceErrorKind::kDeviceError ||
                         kind == devices::DeviceErrorKind::kPositionLost;
    if (opt.resume_id && begun.error().device == "stage" && unhomed) {
      ctx.err << fmt::format(
          "palpate: the stage lost its position and could not be homed: home it "
          "(palpate stage home --stage {}), then resume\n",
          config.devices.stage);
    }
    return kExitDevice;
  }
  const std::int64_t scan_id = *begun;
  ctx.out << fmt::format("scan {} {} ({}, {})", scan_id, opt.resume_id ? "resumed" : "started",
                         counted(life->start().sequence->planned_points(), "point"),
                         scan::to_string(config.scan.strategy))
          << std::endl;

  ProgressReporter progress(ctx.err, isatty(STDERR_FILENO) == 1);
  const auto on_progress = [&](const scan::ScanProgress& p) {
    if (!opt.quiet) progress.update(p);
  };
  const bool continuous = config.scan.strategy == scan::Strategy::kContinuous;
  scan::ScanOutcome outcome;
  {
    StopSignalScope signals;
    outcome = life->run({.stop = &StopSignalScope::requested(),
                         .pause = nullptr,
                         .on_progress = on_progress,
                         .on_event = {},
                         .on_storage_failure = [&](const storage::StorageError& e) {
                           progress.finish();
                           ctx.err << "palpate: " << e.what() << std::endl;
                         }});
  }
  progress.finish();
  if (outcome.storage_failure)
    return storage_failure(*outcome.storage_failure, outcome.marked_interrupted, scan_id, opt.db_path, ctx);
  const scan::ScanResult& result = outcome.result;

  const std::string status = life->stored_status();
  if (continuous) {
    ctx.out << fmt::format("scan {} {}: {}, {} slid this run, physical duration {:.1f} s", scan_id, status,
                           counted(result.total_samples, "reading"), counted(result.probed_this_run, "line"),
                           result.physical_duration_s)
            << std::endl;
  } else {
    ctx.out << fmt::format("scan {} {}: {}, {} this run, physical duration {:.1f} s", scan_id, status,
                           counted(result.total_samples, "sample"), result.probed_this_run,
                           result.physical_duration_s)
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
    case scan::ScanEnd::kComplete: break;
    case scan::ScanEnd::kInterrupted:
      tell_tip();
      ctx.err << fmt::format(
          "palpate: scan {} interrupted; continue with: palpate scan --resume {} --db {}\n", scan_id, scan_id,
          opt.db_path);
      return kExitInterrupted;
    case scan::ScanEnd::kDeviceFailure:
      ctx.err << "palpate: " << result.error->describe() << "\n";
      tell_tip();
      ctx.err << fmt::format(
          "palpate: scan {} interrupted; continue with: palpate scan --resume {} --db {}\n", scan_id, scan_id,
          opt.db_path);
      return kExitDevice;
    case scan::ScanEnd::kNoSurface:
      tell_tip();
      ctx.err << fmt::format("palpate: scan {} failed: {}\n", scan_id, result.failure);
      return kExitFailure;
    case scan::ScanEnd::kSafetyAbort:
      tell_tip();
      ctx.err << fmt::format("palpate: scan {} failed: force above the safety limit ({} g)\n", scan_id,
                             config.probe.safety_force_limit_g);
      return kExitFailure;
  }

  // Without the map too, a scan that found no contact anywhere failed (exit 1, command_context.cpp).
  if (opt.no_map) scan::require_something_to_map(life->repository(), scan_id);
  if (!opt.no_map) {
    scan::MapRequest request;
    request.scan_id = scan_id;
    request.default_directory = folder_beside(opt.db_path);
    if (!opt.map_out.empty()) request.image = opt.map_out;
    if (scan::map_value_count(config.region, request.resolution_mm) >
        static_cast<double>(scan::kMaxMapValues)) {
      // Making it would exhaust the memory after the scan is safely stored.
      ctx.err << fmt::format(
          "palpate: scan {} is complete, but its map at {:g} mm would have more than {} values; "
          "make it with: palpate map {} --db {} --resolution-mm {:g}\n",
          scan_id, request.resolution_mm, scan::kMaxMapValues, scan_id, opt.db_path,
          scan::finest_map_resolution_mm(config.region));
      return kExitStorage;
    }
    try {
      const scan::MapReport report = life->make_map(request);
      print_map_report(report, ctx.out);
    } catch (const scan::NothingToMapError&) {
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
  scan->add_option("--db", opt->db_path, "Scan database: an SQLite file, or a postgresql:// URI")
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

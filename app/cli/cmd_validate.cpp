// `palpate validate`: the force sensing checked against known tip loads (the paper's
// Experiment I), and `palpate validations`, the stored ones.

#include <unistd.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "database_command.hpp"
#include "output_folder.hpp"
#include "palp/devices/operator_io/operator_tip_loader.hpp"
#include "palp/mapping/procedures/calibration_records.hpp"
#include "palp/mapping/procedures/validation.hpp"
#include "palp/mapping/procedures/validation_plot.hpp"
#include "palp/mapping/procedures/validation_record.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/validation_plan.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/storage_error.hpp"
#include "palp/storage/validation_repository.hpp"
#include "stop_signals.hpp"
#include "validation_output.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

struct ValidateOptions {
  std::string config_path;
  std::string plan_path;
  std::string db_path = "palpate.db";
  std::string image;
  std::optional<std::string> weights;
  bool yes = false;
  bool json = false;
};

int run_validate(const ValidateOptions& opt, CommandContext& ctx) {
  // Everything that can be wrong with the input is refused before a device or the database
  // is touched.
  scan::ScanConfig config = scan::load_scan_config(opt.config_path);
  scan::apply_calibrations_from_file(config, opt.db_path);
  const procedures::ValidationPlan plan =
      opt.plan_path.empty() ? procedures::table_iv_plan() : procedures::load_validation_plan(opt.plan_path);
  const std::string weights = opt.weights ? *opt.weights : rig::default_weights(config);
  if (weights.empty()) throw UsageError("--weights: must not be empty");
  const bool by_operator = weights == rig::kOperatorWeights;
  if (by_operator && !opt.yes && isatty(STDIN_FILENO) != 1) {
    throw UsageError(
        "validate: the operator hangs the weights and confirms each at a prompt, but standard input is not a "
        "terminal: pass --yes to take each instruction as done, or --weights URI for a pulley that hangs "
        "them");
  }
  if (!opt.image.empty()) check_output_file("--image", opt.image);
  storage::Database::check_writable(opt.db_path);
  const std::filesystem::path image_folder = folder_beside(opt.db_path);

  if (config.devices.all_simulated()) ctx.err << "palpate: using the built-in simulator\n";
  auto opened = rig::open_validation_devices(config, weights);
  if (!opened) throw DeviceFailure(opened.error());

  StopSignalScope signals;
  std::unique_ptr<devices::operator_io::TipLoader> operator_loader;
  if (by_operator)
    operator_loader = std::make_unique<devices::operator_io::OperatorTipLoader>(
        ctx.err, STDIN_FILENO, opt.yes, StopSignalScope::requested());
  devices::operator_io::TipLoader& loader = opened->loader ? *opened->loader : *operator_loader;
  procedures::ValidationRig rig{*opened->robot, loader, *opened->clock};
  const procedures::ValidationOutcome outcome = procedures::run_validation(
      plan, rig, StopSignalScope::requested(), [&](const procedures::ValidationStep& step) {
        if (step.repeat == 0 && step.load == 0 && step.what.rfind("configuration", 0) == 0)
          ctx.err << "palpate: " << step.what << "\n";
      });
  if (outcome.unload_error) {
    ctx.err << "palpate: taking the weights off failed: " << outcome.unload_error->describe()
            << "; take them off by hand\n";
  }
  if (outcome.end == procedures::ValidationEnd::kInterrupted || StopSignalScope::requested().load()) {
    ctx.err << "palpate: validation interrupted; nothing stored\n";
    return kExitInterrupted;
  }
  if (outcome.end == procedures::ValidationEnd::kDeviceFailure) {
    ctx.err << "palpate: validation stopped; nothing stored\n";
    throw DeviceFailure(*outcome.error);
  }

  storage::Database db = storage::Database::open(opt.db_path);
  const procedures::CalibrationsInForce calibrations = procedures::calibration_ids_in_force(config);
  const storage::ValidationRecord record =
      procedures::validation_record(config, plan, outcome.summary, weights, calibrations, PALP_VERSION);
  const std::string title = fmt::format("Force sensing, model kappa {:g}, theta_c {:g} deg",
                                        record.model_kappa, record.model_theta_c_deg);
  std::filesystem::path image_written;
  storage::ValidationRepository repo(db);
  std::int64_t id = 0;
  try {
    id = repo.store_validation(
        record, procedures::validation_row_records(outcome.rows), [&](std::int64_t new_id) {
          image_written = opt.image.empty() ? image_folder / fmt::format("validation_{}.png", new_id)
                                            : std::filesystem::path(opt.image);
          procedures::write_validation_plot(image_written, outcome.rows, outcome.summary, title);
          return image_written.string();
        });
  } catch (const storage::StorageError&) {
    // The image of a validation that is not stored would be an orphan.
    std::error_code ignored;
    if (!image_written.empty()) std::filesystem::remove(image_written, ignored);
    throw;
  } catch (const std::runtime_error& e) {
    ctx.err << "palpate: " << e.what() << "; nothing stored\n";
    return kExitStorage;
  }
  const auto stored = repo.get_validation(id);
  if (opt.json) {
    ctx.out << validation_json(*stored, outcome.rows).dump() << "\n";
  } else {
    print_validation(ctx.out, *stored, outcome.rows);
  }
  return kExitOk;
}

}  // namespace

void register_validate_commands(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<ValidateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Check the intrinsic force sensing against known loads hung on the tip (the paper's Experiment I, "
      "Table IV); prints the table, writes a scatter plot, stores the result");
  cmd->add_option("--config", opt->config_path,
                  "Scan configuration naming the rig: devices, [robot] model, "
                  "[loadcells] (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--plan", opt->plan_path, "Plan (TOML): configurations, loads, repeats (default: Table IV)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--db", opt->db_path, "Database: an SQLite file, or a postgresql:// URI")
      ->capture_default_str()
      ->check(database_path_check());
  cmd->add_option("--image", opt->image,
                  "Scatter plot PNG (default: validation_<ID>.png beside the database)");
  cmd->add_option(
      "--weights", opt->weights,
      "Who hangs the loads: 'operator' (by hand, confirmed at a prompt), or a pulley's URI ('sim', "
      "tcp://... of palpate sim); default: 'sim' with simulated devices, else 'operator'");
  cmd->add_flag("--yes", opt->yes,
                "With --weights operator: print each instruction and go on without a prompt");
  cmd->add_flag("--json", opt->json, "print one JSON object");
  cmd->callback([opt, &ctx] { ctx.exit_code = run_validate(*opt, ctx); });

  auto db_path = std::make_shared<std::string>("palpate.db");
  auto as_json = std::make_shared<bool>(false);
  CLI::App* list = app.add_subcommand("validations", "List the stored validations, newest first");
  list->add_option("--db", *db_path, "Database: an SQLite file, or a postgresql:// URI")
      ->capture_default_str()
      ->check(database_path_check());
  list->add_flag("--json", *as_json, "print one JSON object");
  list->callback([db_path, as_json, &ctx] {
    try {
      storage::Database db = storage::Database::open(*db_path, {storage::OpenOptions::Mode::kRead});
      storage::ValidationRepository repo(db);
      print_validation_list(ctx.out, *db_path, repo.list_validations(), *as_json);
    } catch (const storage::StorageError& e) {
      if (e.kind() != storage::StorageError::Kind::kNotFound) throw;
      throw UsageError(std::string("--db: ") + e.what());
    }
  });
}

}  // namespace palp::cli

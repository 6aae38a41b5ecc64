#include "cli.hpp"

#include <exception>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "map_report.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::app {

DeviceFailure::DeviceFailure(devices::DeviceError error, std::string hint)
    : std::runtime_error(error.describe()), error_(std::move(error)), hint_(std::move(hint)) {}

int report_exception(std::ostream& err) {
  try {
    throw;
  } catch (const UsageError& e) {
    err << "palpate: " << e.what() << "\n";
    return kExitUsage;
  } catch (const scan::NothingToMapError& e) {
    err << "palpate: " << e.what() << "\n";
    return kExitFailure;
  } catch (const DeviceFailure& e) {
    if (e.error().kind == devices::DeviceErrorKind::kLimit) {
      err << "palpate: " << e.what()
          << (e.hint().empty() ? "" : " (refused before sending; check " + e.hint() + ")") << "\n";
      return kExitUsage;
    }
    err << "palpate: " << e.what() << "\n";
    return kExitDevice;
  } catch (const palp::storage::StorageError& e) {
    err << "palpate: " << e.what() << "\n";
    return kExitStorage;
  } catch (const std::invalid_argument& e) {
    // Bad values reaching the model (out-of-range angles, bad config) are usage errors.
    err << "palpate: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    err << "palpate: internal error: " << e.what() << "\n";
    return kExitFailure;
  }
}

CLI::Validator database_path_check() {
  return CLI::Validator(
      [](const std::string& value) { return value.empty() ? std::string("must not be empty") : ""; }, "FILE");
}

std::string counted(long long count, const std::string& singular, const std::string& plural) {
  return std::to_string(count) + " " + (count == 1 ? singular : plural.empty() ? singular + "s" : plural);
}

int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
        const devices::TransportOpener* opener) {
  CommandContext ctx{out, err, kExitOk, opener};
  CLI::App app{"palpate: tissue stiffness mapping with a continuum robot's intrinsic force sensing",
               "palpate"};
  app.set_version_flag("--version", std::string(PALP_VERSION));
  app.require_subcommand(1);
  register_core_commands(app, ctx);
  register_stage_command(app, ctx);
  register_robot_command(app, ctx);
  register_sim_command(app, ctx);
  register_scan_commands(app, ctx);
  register_scan_run_command(app, ctx);
  register_map_commands(app, ctx);
  register_compare_command(app, ctx);
  register_serve_command(app, ctx);
  register_validate_commands(app, ctx);
  register_calibration_commands(app, ctx);
  register_calibrate_command(app, ctx);
  register_register_command(app, ctx);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e, out, err);
  } catch (const CLI::ParseError& e) {
    app.exit(e, err, err);
    return kExitUsage;
  } catch (...) {
    return report_exception(err);
  }
  return ctx.exit_code;
}

}  // namespace palp::app

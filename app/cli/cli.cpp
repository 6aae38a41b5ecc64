#include "cli.hpp"

#include <ostream>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace palp::cli {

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
  register_plan_command(app, ctx);
  register_scans_commands(app, ctx);
  register_export_command(app, ctx);
  register_scan_command(app, ctx);
  register_map_command(app, ctx);
  register_compare_command(app, ctx);
  register_serve_command(app, ctx);
  register_validate_commands(app, ctx);
  register_calibration_commands(app, ctx);
  register_calibrate_command(app, ctx);
  register_register_command(app, ctx);
  register_db_commands(app, ctx);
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

}  // namespace palp::cli

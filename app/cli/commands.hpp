#pragma once
// The command groups of the palpate command line, one cmd_*.cpp each; cli.cpp registers them
// all on the one CLI11 app.

#include <CLI/CLI.hpp>

#include "command_context.hpp"

namespace palp::cli {

void register_core_commands(CLI::App& app, CommandContext& ctx);         // analyze, statics, sense
void register_stage_command(CLI::App& app, CommandContext& ctx);         // stage
void register_robot_command(CLI::App& app, CommandContext& ctx);         // robot
void register_sim_command(CLI::App& app, CommandContext& ctx);           // sim
void register_scan_command(CLI::App& app, CommandContext& ctx);          // scan (and --resume)
void register_plan_command(CLI::App& app, CommandContext& ctx);          // plan (no device)
void register_scans_commands(CLI::App& app, CommandContext& ctx);        // scans, show
void register_export_command(CLI::App& app, CommandContext& ctx);        // export
void register_map_command(CLI::App& app, CommandContext& ctx);           // map
void register_compare_command(CLI::App& app, CommandContext& ctx);       // compare (raster vs adaptive)
void register_validate_commands(CLI::App& app, CommandContext& ctx);     // validate, validations
void register_serve_command(CLI::App& app, CommandContext& ctx);         // serve (the operator console)
void register_calibration_commands(CLI::App& app, CommandContext& ctx);  // calibrations, calibration show
void register_calibrate_command(CLI::App& app, CommandContext& ctx);     // calibrate kinematics|loadcells
void register_register_command(CLI::App& app, CommandContext& ctx);      // register (the sample's frame)
void register_db_commands(CLI::App& app, CommandContext& ctx);           // db push (a rig's file to a lab's)

}  // namespace palp::cli

// `palpate register`: the sample's registration. The tip is brought over marks of the sample
// whose sample coordinates are known (the operator jogging the stage at a prompt, or the
// simulator's operator), the stage position is read through the stage's driver at each, and
// the sample -> stage map is fitted and stored as a calibration record of kind
// `registration`. Nothing is stored unless every mark was sighted: a stop signal (exit 130),
// a device failure (exit 3) or bad input (exit 2) leaves the database as it was.

#include <iostream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "calibration_command.hpp"
#include "commands.hpp"
#include "database_command.hpp"
#include "flag_values.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/printable_text.hpp"
#include "palp/devices/motion_limits.hpp"
#include "palp/devices/operator_io/operator_prompts.hpp"
#include "palp/devices/sim/simulated_operator.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/procedures/calibration_records.hpp"
#include "palp/mapping/procedures/sample_registration.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/rig/simulator_setup.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "stop_signals.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

struct RegisterOptions {
  std::string config_path;
  std::string db = kDefaultDb;
  std::vector<std::string> marks;     // "X,Y" in sample mm
  std::vector<std::string> stage_mm;  // "X,Y": stage positions already read, one per mark
  std::optional<std::string> rig;
  std::optional<std::string> operator_name;
  double sighting_noise_mm = devices::sim::kDefaultSightingNoiseMm;
  double settle_s = 0.2;
  bool json = false;
};

// "X,Y" in mm, each a decimal number within [lo_mm, hi_mm] (per axis).
Eigen::Vector2d parse_pair(const std::string& flag, const std::string& text, const Eigen::Vector2d& lo_mm,
                           const Eigen::Vector2d& hi_mm, const char* bounds_name) {
  const auto comma = text.find(',');
  std::optional<double> x, y;
  if (comma != std::string::npos) {
    x = parse_decimal(text.substr(0, comma));
    y = parse_decimal(text.substr(comma + 1));
  }
  if (!x || !y) throw UsageError(fmt::format("{}: '{}' is not X,Y in mm", flag, core::printable(text)));
  const Eigen::Vector2d v(*x, *y);
  for (int a = 0; a < 2; ++a) {
    if (v(a) < lo_mm(a) || v(a) > hi_mm(a)) {
      throw UsageError(fmt::format("{}: '{}' is outside {}: x [{:g}, {:g}], y [{:g}, {:g}] mm", flag, text,
                                   bounds_name, lo_mm.x(), hi_mm.x(), lo_mm.y(), hi_mm.y()));
    }
  }
  return v;
}

// A mark's sample coordinates lie within what any stage can reach.
Eigen::Vector2d parse_mark(const std::string& text) {
  const Eigen::Vector2d reach(devices::kGrblMaxPositionMm, devices::kGrblMaxPositionMm);
  return parse_pair("--mark", text, -reach, reach, "the stage positions GRBL takes");
}

// A stage position read with the tip over a mark lies within the stage's travel.
Eigen::Vector2d parse_stage_position(const std::string& text, const scan::StageLimits& stage) {
  return parse_pair("--stage-mm", text, {stage.min_mm[0], stage.min_mm[1]},
                    {stage.max_mm[0], stage.max_mm[1]}, "the stage's travel");
}

// A fit is stored only if it is finite and puts the marks inside the stage's travel.
void require_usable_fit(const procedures::RegistrationResult& result, const scan::StageLimits& stage,
                        const char* source) {
  if (const auto problem = procedures::registration_fit_problem(result, {stage.min_mm[0], stage.min_mm[1]},
                                                                {stage.max_mm[0], stage.max_mm[1]})) {
    throw UsageError(fmt::format("{}: {}; nothing stored", source, *problem));
  }
}

// The marks' sample coordinates: --mark, or on the simulator the phantom's corners (its
// origin and the ends of its x and y edges, as an operator reads them off the sample).
std::vector<Eigen::Vector2d> marks_of(const RegisterOptions& opt, const scan::ScanConfig& config,
                                      bool simulated) {
  std::vector<Eigen::Vector2d> marks;
  for (const auto& m : opt.marks) marks.push_back(parse_mark(m));
  const devices::sim::WorldConfig* world = rig::simulated_world(config);
  if (marks.empty() && simulated && world) {
    const auto& size = world->phantom.size_mm;
    marks = {{0.0, 0.0}, {size[0], 0.0}, {0.0, size[1]}};
  }
  if (marks.empty()) {
    throw UsageError("register: give the sample coordinates of the marks: --mark X,Y (at least twice)");
  }
  std::vector<Eigen::Vector2d> marks_m;
  marks_m.reserve(marks.size());
  for (const auto& k : marks) marks_m.push_back(core::mm_to_m(k));
  core::check_registration_marks(marks_m);  // refused before anything moves
  return marks;
}

procedures::RecordOrigin origin(const RegisterOptions& o, const scan::ScanConfig& config,
                                std::string source) {
  return record_origin(o.rig, o.operator_name, config, std::move(source));
}

void print(CommandContext& ctx, const procedures::RegistrationResult& r, std::int64_t id,
           const procedures::RecordOrigin& o, bool as_json) {
  const Eigen::Vector2d origin_mm = core::m_to_mm(r.fit.registration.p_origin_S_m);
  const double rotation_deg = core::rad_to_deg(r.fit.registration.theta_rad);
  const double rms_mm = core::m_to_mm(r.fit.rms_m);
  if (as_json) {
    json marks = json::array();
    for (std::size_t i = 0; i < r.marks.size(); ++i) {
      const auto& m = r.marks[i];
      marks.push_back({{"sample_mm", {m.sample_mm.x(), m.sample_mm.y()}},
                       {"stage_mm", {m.stage_mm.x(), m.stage_mm.y()}},
                       {"residual_mm", core::m_to_mm(r.fit.residuals_m[i])}});
    }
    ctx.out << json{{"origin_mm", {origin_mm.x(), origin_mm.y()}},
                    {"rotation_deg", rotation_deg},
                    {"rms_mm", rms_mm},
                    {"marks", marks},
                    {"rig", o.rig},
                    {"source", o.source},
                    {"calibration_id", id}}
                   .dump()
            << "\n";
    return;
  }
  ctx.out << fmt::format("registration {} of rig '{}' ({} from {})\n", id, o.rig,
                         counted(r.fit.marks, "mark"), o.source);
  ctx.out << fmt::format("{:>6}  {:>16}  {:>18}  {:>11}\n", "mark", "sample_mm", "stage_mm", "residual_mm");
  for (std::size_t i = 0; i < r.marks.size(); ++i) {
    const auto& m = r.marks[i];
    ctx.out << fmt::format("{:>6}  {:>16}  {:>18}  {:>11.3f}\n", i + 1,
                           fmt::format("({:g}, {:g})", m.sample_mm.x(), m.sample_mm.y()),
                           fmt::format("({:.3f}, {:.3f})", m.stage_mm.x(), m.stage_mm.y()),
                           core::m_to_mm(r.fit.residuals_m[i]));
  }
  ctx.out << fmt::format("  origin_mm     ({:.3f}, {:.3f})  stage position over the sample's (0, 0)\n",
                         origin_mm.x(), origin_mm.y());
  ctx.out << fmt::format("  rotation_deg  {:.3f}\n", rotation_deg);
  ctx.out << fmt::format("  rms_mm        {:.3f}\n", rms_mm);
  ctx.out << "use it in a scan config: [calibration] registration = \"latest\" (or " << id
          << "); the region is then in sample coordinates\n";
}

int run_register(const RegisterOptions& opt, CommandContext& ctx) {
  scan::ScanConfig config = scan::load_scan_config(opt.config_path);
  // The rig's other calibrations (a calibrated kinematics moves the tip), not a previous
  // registration: this one replaces it.
  config.calibration.registration = {};
  scan::apply_calibrations_from_file(config, opt.db);
  storage::Database::check_writable(opt.db);
  const bool simulated = config.devices.simulated;
  const std::vector<Eigen::Vector2d> marks_mm = marks_of(opt, config, simulated);
  const core::Configuration psi = scan::choose_probing_configuration(config);

  if (!opt.stage_mm.empty()) {
    // Stage positions read earlier (e.g. with `palpate stage position`): no device is touched.
    if (opt.stage_mm.size() != marks_mm.size()) {
      throw UsageError(fmt::format("--stage-mm: {} given for {}", opt.stage_mm.size(),
                                   counted(static_cast<long long>(marks_mm.size()), "mark")));
    }
    std::vector<procedures::RegistrationMark> marks;
    for (std::size_t i = 0; i < marks_mm.size(); ++i)
      marks.push_back({marks_mm[i], parse_stage_position(opt.stage_mm[i], config.stage)});
    const auto result = procedures::fit_registration_marks(std::move(marks), psi);
    require_usable_fit(result, config.stage, "--stage-mm");
    const auto o = origin(opt, config, "--stage-mm");
    const std::int64_t id = store_calibration(opt.db, procedures::registration_record(result, o));
    print(ctx, result, id, o, opt.json);
    return kExitOk;
  }
  if (!simulated && !devices::operator_io::stdin_is_terminal()) {
    throw UsageError(
        "register: no terminal to sight the marks at: run it on a terminal, or give the stage position of "
        "each "
        "mark with --stage-mm X,Y");
  }
  procedures::RegistrationOptions options;
  options.marks_mm = marks_mm;
  options.psi = psi;
  options.safe_z_mm = config.region.safe_z_mm;
  options.settle_s = opt.settle_s;
  const auto o = origin(opt, config, simulated ? "simulated operator" : "prompt");

  auto opened = rig::open_rig(config);
  if (!opened) throw DeviceFailure(opened.error());
  StopSignalScope signals;
  options.stop = &StopSignalScope::requested();
  std::unique_ptr<devices::operator_io::MarkSighter> sighter;
  if (opened->simulator) {
    // The simulated operator sees where the phantom lies; the fit sees only the stage.
    sighter = std::make_unique<devices::sim::SimulatedOperator>(opened->simulator->world(), *opened->stage,
                                                                opt.sighting_noise_mm,
                                                                opened->simulator->config().world.seed);
  } else {
    sighter = std::make_unique<devices::operator_io::PromptMarkSighter>(
        std::cin, ctx.err, StopSignalScope::requested(), *opened->stage);
  }
  auto result =
      procedures::run_sample_registration(*opened->stage, *opened->robot, *opened->clock, *sighter, options);
  if (!result) {
    if (result.error().kind == devices::DeviceErrorKind::kInterrupted) {
      ctx.err << "palpate: " << result.error().describe() << "\n";
      return kExitInterrupted;
    }
    throw DeviceFailure(result.error());
  }
  require_usable_fit(*result, config.stage, "register");
  const std::int64_t id = store_calibration(opt.db, procedures::registration_record(*result, o));
  print(ctx, *result, id, o, opt.json);
  return kExitOk;
}

}  // namespace

void register_register_command(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<RegisterOptions>();
  CLI::App* cmd = app.add_subcommand("register",
                                     "Register the sample: bring the tip over marks of known sample "
                                     "coordinates, read the stage at each, fit "
                                     "the sample -> stage map (rotation about z, origin) and store it; scans "
                                     "with [calibration] registration "
                                     "then plan and map in sample coordinates");
  cmd->add_option("--config", opt->config_path,
                  "the rig's scan configuration (TOML): devices, robot and its probing configuration, "
                  "region.safe_z_mm, [simulator]")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--db", opt->db, "database the registration is stored in")
      ->capture_default_str()
      ->check(database_path_check());
  cmd->add_option("--mark", opt->marks,
                  "X,Y: a mark's sample coordinates in mm, repeated, at least twice (default on the "
                  "simulator: the phantom's corners (0,0), (length,0), (0,width))");
  cmd->add_option("--stage-mm", opt->stage_mm,
                  "X,Y: the stage position (mm) with the tip over each --mark, in their order: fit them "
                  "without touching a device");
  cmd->add_option("--rig", opt->rig,
                  "the rig's name the record is stored under (default: the config's calibration.rig)")
      ->check(plain_name());
  cmd->add_option("--operator", opt->operator_name, "who registers (default: the config's scan.operator)")
      ->check(plain_name());
  cmd->add_option("--sighting-noise-mm", opt->sighting_noise_mm,
                  "simulator only: the simulated operator's sighting error (std per axis)")
      ->check(decimal_in(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--settle-s", opt->settle_s, "wait with the tip over a mark before reading the stage")
      ->check(decimal_in(0.0, 60.0))
      ->capture_default_str();
  cmd->add_flag("--json", opt->json, "print one JSON object");
  cmd->footer(
      "Exit status: 0 stored; 2 bad arguments, configuration or marks, or no terminal to sight the marks at "
      "(the message names --stage-mm); 3 device failure; 4 database failure; 130 stopped by SIGINT, SIGTERM "
      "or SIGHUP (nothing stored).");
  cmd->callback([opt, &ctx] { ctx.exit_code = run_register(*opt, ctx); });
}

}  // namespace palp::cli

// `palpate plan`: the grid, bounding box and estimated duration of a scan configuration,
// touching no device.

#include <cmath>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/continuous_scan.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

std::string format_duration(double seconds) {
  const auto total = static_cast<long long>(std::llround(seconds));
  const long long h = total / 3600;
  const long long m = (total % 3600) / 60;
  const long long s = total % 60;
  if (h > 0) return fmt::format("{}h {:02}m {:02}s", h, m, s);
  if (m > 0) return fmt::format("{}m {:02}s", m, s);
  return fmt::format("{:.1f} s", seconds);
}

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

}  // namespace

void register_plan_command(CLI::App& app, CommandContext& ctx) {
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

}  // namespace palp::cli

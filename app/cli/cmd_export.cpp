// `palpate export`: the samples of a scan (the readings of a continuous one), or with --curves
// its probes' force-indentation curves, as CSV or JSON.

#include <fstream>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "database_command.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"

namespace palp::cli {

void register_export_command(CLI::App& app, CommandContext& ctx) {
  struct Options {
    std::string id;
    std::string format;
    std::string out;
    std::string db = kDefaultDb;
    bool curves = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("export",
                                     "Write the samples of a scan (the readings of a continuous one) as "
                                     "CSV or JSON (units in the column names)");
  cmd->add_option("ID", opts->id, "scan id or UUID")->required();
  cmd->add_option("--format", opts->format, "csv or json")->required()->check(CLI::IsMember({"csv", "json"}));
  cmd->add_option("--out", opts->out, "output file (default: standard output)");
  cmd->add_flag(
      "--curves", opts->curves,
      "the probes' force-indentation curves, one row per load-cell reading (not for continuous scans)");
  cmd->add_option("--db", opts->db, "scan database")->capture_default_str()->check(database_path_check());
  cmd->callback([opts, &ctx] {
    run_guarded(ctx, [&] {
      storage::Database db = open_for_reading(opts->db);
      storage::Repository repo(db);
      const storage::ScanRecord scan = scan_by_id_or_uuid(repo, opts->id, opts->db);
      const bool continuous = scan.strategy == scan::to_string(scan::Strategy::kContinuous);
      if (opts->curves && continuous)
        throw UsageError(
            fmt::format("--curves: scan {} is continuous: its lines have readings, not probe curves "
                        "(export it without --curves)",
                        scan.id));
      const auto samples = continuous ? std::vector<storage::SampleRecord>{} : repo.list_samples(scan.id);
      const auto readings = continuous ? repo.list_readings(scan.id) : std::vector<storage::ReadingRecord>{};
      std::ofstream file;
      if (!opts->out.empty()) {
        file.open(opts->out, std::ios::binary | std::ios::trunc);
        if (!file) throw UsageError(fmt::format("--out: cannot write '{}'", opts->out));
      }
      std::ostream& out = opts->out.empty() ? ctx.out : file;
      if (opts->curves) {
        const auto curves = repo.list_scan_curves(scan.id);
        if (opts->format == "csv") {
          scan::write_curves_csv(out, curves);
        } else {
          scan::write_curves_json(out, scan, curves);
        }
        out.flush();
        if (!out) throw UsageError(fmt::format("--out: writing '{}' failed", opts->out));
        if (!opts->out.empty())
          ctx.err << fmt::format("wrote {} of scan {} to {}\n",
                                 counted(static_cast<long long>(curves.size()), "curve reading"), scan.id,
                                 opts->out);
        return;
      }
      if (continuous) {
        if (opts->format == "csv") {
          scan::write_readings_csv(out, readings);
        } else {
          scan::write_readings_json(out, scan, readings);
        }
      } else if (opts->format == "csv") {
        scan::write_samples_csv(out, samples);
      } else {
        scan::write_samples_json(out, scan, samples);
      }
      out.flush();
      if (!out) throw UsageError(fmt::format("--out: writing '{}' failed", opts->out));
      if (!opts->out.empty()) {
        ctx.err << fmt::format("wrote {} of scan {} to {}\n",
                               continuous ? counted(static_cast<long long>(readings.size()), "reading")
                                          : counted(static_cast<long long>(samples.size()), "sample"),
                               scan.id, opts->out);
      }
    });
  });
}

}  // namespace palp::cli

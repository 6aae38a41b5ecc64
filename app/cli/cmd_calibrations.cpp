// `palpate calibrations` and `palpate calibration show ID`: the calibration records of the
// database (calibration_repository.hpp), as the calibrate commands stored them.

#include <algorithm>
#include <cctype>
#include <memory>
#include <ostream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "database_command.hpp"
#include "palp/storage/calibration_repository.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using storage::CalibrationRecord;

// The stored JSON texts; the table checks they are JSON, so a parse failure is a broken file.
json parsed(const std::string& text) { return json::parse(text); }

json calibration_json(const CalibrationRecord& c, bool with_measurements) {
  json j = {{"id", c.id},
            {"kind", storage::to_string(c.kind)},
            {"created_at", c.created_at},
            {"operator", c.operator_name},
            {"software_version", c.software_version},
            {"rig", c.rig},
            {"values", parsed(c.values_json)},
            {"quality", parsed(c.quality_json)}};
  if (with_measurements) j["measurements"] = parsed(c.measurements_json);
  return j;
}

// One value for a line of text: numbers in %g with 6 digits, arrays as [a, b, c].
std::string value_text(const json& v) {
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + value_text(v[i]);
    return s + "]";
  }
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

std::string values_line(const json& values) {
  std::string s;
  for (const auto& [key, v] : values.items()) s += (s.empty() ? "" : "  ") + key + " " + value_text(v);
  return s;
}

std::int64_t calibration_id(const std::string& text) {
  const bool numeric = !text.empty() && text.size() < 19 &&
                       std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
  if (!numeric) throw UsageError(fmt::format("ID: a calibration id is a number, got '{}'", text));
  return std::stoll(text);
}

void register_list(CLI::App& app, CommandContext& ctx) {
  struct Options {
    std::string db = kDefaultDb;
    bool json = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd =
      app.add_subcommand("calibrations", "List the calibration records in a database, newest first");
  cmd->add_option("--db", opts->db, "database")->capture_default_str()->check(database_path_check());
  cmd->add_flag("--json", opts->json, "print one JSON object");
  cmd->callback([opts, &ctx] {
    run_guarded(ctx, [&] {
      storage::Database db = open_for_reading(opts->db);
      storage::CalibrationRepository repo(db);
      const auto all = repo.list();
      if (opts->json) {
        json list = json::array();
        for (const auto& c : all) list.push_back(calibration_json(c, false));
        ctx.out << json{{"database", opts->db}, {"calibrations", list}}.dump() << "\n";
        return;
      }
      if (all.empty()) {
        ctx.out << fmt::format("no calibrations in {}\n", opts->db);
        return;
      }
      ctx.out << fmt::format("{:>4}  {:<12}  {:<12}  {:<24}  {:<10}  {}\n", "ID", "KIND", "RIG", "CREATED",
                             "OPERATOR", "VALUES");
      for (const auto& c : all) {
        ctx.out << fmt::format("{:>4}  {:<12}  {:<12}  {:<24}  {:<10}  {}\n", c.id,
                               storage::to_string(c.kind), c.rig, c.created_at, c.operator_name,
                               values_line(parsed(c.values_json)));
      }
    });
  });
}

void register_show(CLI::App& app, CommandContext& ctx) {
  struct Options {
    std::string id;
    std::string db = kDefaultDb;
    bool json = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* family = app.add_subcommand("calibration", "One calibration record");
  family->require_subcommand(1);
  CLI::App* cmd =
      family->add_subcommand("show", "Show one calibration: values, fit quality and measurements");
  cmd->add_option("ID", opts->id, "calibration id")->required();
  cmd->add_option("--db", opts->db, "database")->capture_default_str()->check(database_path_check());
  cmd->add_flag("--json", opts->json, "print one JSON object");
  cmd->callback([opts, &ctx] {
    const std::int64_t id = calibration_id(opts->id);
    run_guarded(ctx, [&] {
      storage::Database db = open_for_reading(opts->db);
      storage::CalibrationRepository repo(db);
      const auto c = repo.get(id);
      if (!c) throw UsageError(fmt::format("ID: no calibration {} in {}", id, opts->db));
      if (opts->json) {
        ctx.out << calibration_json(*c, true).dump() << "\n";
        return;
      }
      ctx.out << fmt::format("calibration {} ({})\n", c->id, storage::to_string(c->kind));
      ctx.out << fmt::format("  rig          {}\n", c->rig);
      ctx.out << fmt::format("  created      {}\n", c->created_at);
      ctx.out << fmt::format("  operator     {}\n", c->operator_name);
      ctx.out << fmt::format("  software     palpate {}\n", c->software_version);
      const json values = parsed(c->values_json);
      const json quality = parsed(c->quality_json);
      for (const auto& [key, v] : values.items()) {
        ctx.out << fmt::format("  {:<12} {}\n", key, value_text(v));
      }
      for (const auto& [key, v] : quality.items()) {
        ctx.out << fmt::format("  {:<12} {}\n", key, value_text(v));
      }
      ctx.out << "  measurements " << parsed(c->measurements_json).dump() << "\n";
    });
  });
}

}  // namespace

void register_calibration_commands(CLI::App& app, CommandContext& ctx) {
  register_list(app, ctx);
  register_show(app, ctx);
}

}  // namespace palp::cli

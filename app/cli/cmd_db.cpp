// `palpate db push`: a rig's own scan database copied into a lab's (storage/push.hpp), once or,
// with --follow, again and again as the rig writes.

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "database_command.hpp"
#include "flag_values.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/push.hpp"
#include "palp/storage/repository.hpp"
#include "stop_signals.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

struct PushOptions {
  std::string db = kDefaultDb;
  std::string to;
  std::optional<std::string> scan;
  bool follow = false;
  double interval_s = 1.0;
  long long rows_per_commit = 2000;
  bool json = false;
};

json rows_json(const storage::PushedRows& r) {
  return {{"samples", r.samples},
          {"curve_readings", r.curve_readings},
          {"surface_contacts", r.surface_contacts},
          {"lines", r.lines},
          {"readings", r.readings},
          {"events", r.events},
          {"maps", r.maps},
          {"peaks", r.peaks}};
}

json pass_json(const storage::PushPass& pass) {
  json scans = json::array();
  for (const auto& s : pass.scans) {
    json j = {{"uuid", s.uuid},
              {"rig", s.rig},
              {"source_id", s.source_id},
              {"target_id", s.target_id},
              {"status", storage::to_string(s.status)},
              {"created", s.created},
              {"scan_row_updated", s.scan_row_updated},
              {"samples_updated", s.samples_updated},
              {"added", rows_json(s.added)},
              {"held_by_pid", nullptr}};
    if (s.held_by) j["held_by_pid"] = s.held_by->pid;
    scans.push_back(std::move(j));
  }
  return {{"scans", scans}, {"calibrations_added", pass.calibrations_added}, {"stopped", pass.stopped}};
}

// "rows" of one scan's pass, e.g. "12 samples, 960 curve readings, 3 events".
std::string rows_text(const storage::PushedRows& r) {
  std::string out;
  const auto add = [&](long long n, const char* singular, const char* plural) {
    if (n == 0) return;
    out += (out.empty() ? "" : ", ") + counted(n, singular, plural);
  };
  add(r.samples, "sample", "samples");
  add(r.curve_readings, "curve reading", "curve readings");
  add(r.surface_contacts, "surface contact", "surface contacts");
  add(r.lines, "line", "lines");
  add(r.readings, "reading", "readings");
  add(r.events, "event", "events");
  add(r.maps, "map", "maps");
  add(r.peaks, "peak", "peaks");
  return out.empty() ? "nothing new" : out;
}

// One line per scan the pass changed (every scan when `all`): its uuid, rig, status and rows added.
void print_pass(std::ostream& out, const storage::PushPass& pass, bool all) {
  for (const auto& s : pass.scans) {
    if (s.held_by) {
      out << fmt::format("scan {} ({}): skipped, another process (pid {}) is pushing it\n", s.uuid,
                         s.rig.empty() ? "-" : s.rig, s.held_by->pid);
      continue;
    }
    if (!all && !s.changed()) continue;
    std::string rows = rows_text(s.added);
    if (s.samples_updated > 0)
      rows += fmt::format("{}{} read again at the surface", rows.empty() ? "" : "; ",
                          counted(s.samples_updated, "sample"));
    out << fmt::format("scan {} ({}, {}){}: {}\n", s.uuid, s.rig.empty() ? "-" : s.rig,
                       storage::to_string(s.status), s.created ? ", new" : "", rows);
  }
  if (pass.calibrations_added > 0) out << counted(pass.calibrations_added, "calibration") << " added\n";
}

void run_push(CommandContext& ctx, const PushOptions& o) {
  if (o.to.empty()) throw UsageError("--to: the lab database to push into is required");
  std::error_code ec;
  if (!storage::is_postgres_uri(o.to) && !storage::is_postgres_uri(o.db) &&
      std::filesystem::equivalent(o.db, o.to, ec)) {
    throw UsageError(fmt::format("--to: {} is the --db file itself", o.to));
  }
  // The rig's file is only read: opened read-only, never migrated.
  storage::Database source = storage::Database::open(o.db, {.mode = storage::OpenOptions::Mode::kReadOnly});
  storage::Pusher::Options options;
  if (o.scan) {
    storage::Repository repo(source);
    options.scan_id = scan_by_id_or_uuid(repo, *o.scan, o.db).id;
  }
  storage::Database target = storage::Database::open(o.to);
  options.hold_live_scans = o.follow;
  options.rows_per_transaction = static_cast<std::size_t>(o.rows_per_commit);
  const StopSignalScope signals;
  options.stop = &StopSignalScope::requested();
  storage::Pusher pusher(source, target, options);
  const auto report = [&](const storage::PushPass& pass, bool all) {
    if (o.json) {
      ctx.out << pass_json(pass).dump() << std::endl;
    } else {
      print_pass(ctx.out, pass, all);
      ctx.out.flush();
    }
  };
  if (!o.follow) {
    const storage::PushPass pass = pusher.push();
    report(pass, true);
    for (const auto& s : pass.scans) {
      if (s.held_by) ctx.exit_code = kExitStorage;  // not everything asked for was pushed
    }
    if (pass.stopped) ctx.exit_code = kExitInterrupted;
    return;
  }
  bool first = true;
  storage::follow(pusher, std::chrono::milliseconds(static_cast<long long>(o.interval_s * 1000.0)),
                  StopSignalScope::requested(), [&](const storage::PushPass& pass) {
                    // The first pass says where every scan stands; later ones only what changed.
                    if (first || pass.changed()) report(pass, first);
                    first = false;
                  });
  // Stopped by a signal, as asked: what was committed is in the lab database.
}

}  // namespace

void register_db_commands(CLI::App& app, CommandContext& ctx) {
  CLI::App* db = app.add_subcommand("db", "Work with scan databases (push a rig's file into a lab's)");
  db->require_subcommand(1);
  auto o = std::make_shared<PushOptions>();
  CLI::App* push = db->add_subcommand(
      "push", "Copy the scans of a rig's database into a lab database (idempotent, resumable)");
  push->add_option("--db", o->db, "the rig's scan database (only read)")
      ->capture_default_str()
      ->check(database_path_check());
  push->add_option("--to", o->to, "the lab database: a postgresql:// URI (or another file)")
      ->check(database_path_check());
  push->add_option("--scan", o->scan, "push only this scan (its id in --db, or its UUID)");
  push->add_flag("--follow", o->follow, "keep pushing as the rig writes, until SIGINT, SIGTERM or SIGHUP");
  push->add_option("--interval", o->interval_s, "seconds between two passes with --follow")
      ->capture_default_str()
      ->check(decimal_in(0.01, 3600.0));
  push->add_option("--rows-per-commit", o->rows_per_commit,
                   "new rows per transaction in the lab database, about (a sample with its curve, a line "
                   "with its readings is never split)")
      ->capture_default_str()
      ->check(integer_in(1, 1000000));
  push->add_flag("--json", o->json, "print one JSON object per pass");
  push->callback([o, &ctx] { run_guarded(ctx, [&] { run_push(ctx, *o); }); });
}

}  // namespace palp::cli

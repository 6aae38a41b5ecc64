#pragma once
// The real palpate executable as a child process (tests/support/child_process.hpp), with
// bounded waits, and what it left in its database, for the scan end-to-end and kill-and-resume
// tests.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>

#include "child_process.hpp"
#include "fixtures.hpp"

namespace palp::cli::testing {

using ::palp::testing::read_file;
using ::palp::testing::read_fixture;
using ::palp::testing::write_file;

inline std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("text not found: " + from);
  text.replace(at, from.size(), to);
  return text;
}

// The suites' one child-process helper (tests/support/child_process.hpp).
using Child = ::palp::testing::ChildProcess;
using ChildSetup = ::palp::testing::ChildOptions;
using ::palp::testing::kChildSetupFailed;

struct ExeResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs palpate to completion (bounded) and returns its exit code and output.
inline ExeResult run_exe(const std::vector<std::string>& args, const std::string& scratch_prefix,
                         std::chrono::milliseconds timeout = std::chrono::seconds(60),
                         const ChildSetup& setup = {}) {
  const std::vector<std::string> full = ::palp::testing::palpate_args(args);
  const std::string out = scratch_prefix + ".out";
  const std::string err = scratch_prefix + ".err";
  ExeResult r;
  {
    Child child(full, out, err, setup);
    r.code = child.wait_for(timeout);
  }
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

struct StoredSample {
  std::int64_t id = 0;
  int ix = 0;
  int iy = 0;
};

// The samples of a scan, read directly with SQLite (read-only, like an outside observer).
inline std::vector<StoredSample> stored_samples(const std::string& db_path, std::int64_t scan_id) {
  SQLite::Database db(db_path, SQLite::OPEN_READONLY);
  db.setBusyTimeout(5000);
  SQLite::Statement q(db, "SELECT id, ix, iy FROM samples WHERE scan_id = ? ORDER BY probe_order");
  q.bind(1, static_cast<std::int64_t>(scan_id));
  std::vector<StoredSample> out;
  while (q.executeStep())
    out.push_back({q.getColumn(0).getInt64(), q.getColumn(1).getInt(), q.getColumn(2).getInt()});
  return out;
}

// "" when the database or the scan does not exist (yet): a process killed while it created the
// file leaves it without tables.
inline std::string scan_status(const std::string& db_path, std::int64_t scan_id) {
  if (!std::filesystem::exists(db_path)) return "";
  SQLite::Database db(db_path, SQLite::OPEN_READONLY);
  db.setBusyTimeout(5000);
  if (!db.tableExists("scans")) return "";
  SQLite::Statement q(db, "SELECT status FROM scans WHERE id = ?");
  q.bind(1, static_cast<std::int64_t>(scan_id));
  if (!q.executeStep()) return "";
  return q.getColumn(0).getString();
}

}  // namespace palp::cli::testing

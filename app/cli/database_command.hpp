#pragma once
// What the commands that read the database share (scans, show, export, calibrations).

#include <filesystem>
#include <functional>
#include <string>

#include "command_context.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"

namespace palp::cli {

inline constexpr const char* kDefaultDb = "palpate.db";

// Storage failures become one line on stderr naming the file: a missing database is a
// bad --db argument (exit 2); a file that is not ours, newer, corrupt or locked is a
// storage failure (exit 4), and the file is left as it was.
void run_guarded(CommandContext& ctx, const std::function<void()>& body);

// Commands that only read: they work on a read-only medium, and an empty file is an empty
// database to them.
storage::Database open_for_reading(const std::string& path);

// Where files that go with the database (maps, images) are written when not named: beside an
// SQLite file; the current folder for a PostgreSQL database.
std::filesystem::path folder_beside(const std::string& db);

// The scan `id` names, by its numeric id or its UUID, with its live status (a scan another
// process is running shows as running); throws UsageError "ID: no scan 'X' in DB".
storage::ScanRecord scan_by_id_or_uuid(storage::Repository& repo, const std::string& id,
                                       const std::string& db);

}  // namespace palp::cli

#pragma once
// What the commands that read the database share (scans, show, export, calibrations).

#include <functional>
#include <string>

#include "cli.hpp"
#include "palp/storage/database.hpp"

namespace palp::app {

inline constexpr const char* kDefaultDb = "palpate.db";

// Storage failures become one line on stderr naming the file: a missing database is a
// bad --db argument (exit 2); a file that is not ours, newer, corrupt or locked is a
// storage failure (exit 4), and the file is left as it was.
void run_guarded(CommandContext& ctx, const std::function<void()>& body);

// Commands that only read: they work on a read-only medium, and an empty file is an empty
// database to them.
storage::Database open_for_reading(const std::string& path);

}  // namespace palp::app

#include "database_command.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <ostream>
#include <string>

#include <fmt/format.h>

#include "palp/storage/run_lock.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::cli {

void run_guarded(CommandContext& ctx, const std::function<void()>& body) {
  try {
    body();
  } catch (const storage::StorageError& e) {
    if (e.kind() == storage::StorageError::Kind::kNotFound) {
      ctx.err << "palpate: --db: " << e.what() << "\n";
      ctx.exit_code = kExitUsage;
    } else {
      ctx.err << "palpate: " << e.what() << "\n";
      ctx.exit_code = kExitStorage;
    }
  }
}

storage::Database open_for_reading(const std::string& path) {
  storage::OpenOptions options;
  options.mode = storage::OpenOptions::Mode::kRead;
  return storage::Database::open(path, options);
}

std::filesystem::path folder_beside(const std::string& db) {
  if (storage::is_postgres_uri(db)) return std::filesystem::current_path();
  return std::filesystem::absolute(db).parent_path();
}

storage::ScanRecord scan_by_id_or_uuid(storage::Repository& repo, const std::string& id,
                                       const std::string& db) {
  const bool numeric =
      !id.empty() && std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c); });
  std::optional<storage::ScanRecord> scan;
  if (numeric && id.size() < 19) {
    scan = repo.get_scan(std::stoll(id));
  } else {
    scan = repo.find_scan_by_uuid(id);
  }
  if (!scan) throw UsageError(fmt::format("ID: no scan '{}' in {}", id, db));
  scan->status = storage::live_status(db, *scan);
  return *scan;
}

}  // namespace palp::cli

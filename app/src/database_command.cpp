#include "database_command.hpp"

#include <ostream>

#include "palp/storage/storage_error.hpp"

namespace palp::app {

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

}  // namespace palp::app

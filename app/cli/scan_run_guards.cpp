#include "scan_run_guards.hpp"

#include <ostream>

#include <fmt/format.h>

namespace palp::cli {

// The database failed mid-scan (a lock held past the busy timeout, a full disk): the
// session has retracted the tip. If the scan could not be marked interrupted, the run lock,
// released when this process ends, makes it show so.
int storage_failure(const storage::StorageError& e, bool marked, std::int64_t scan_id,
                    const std::string& db_path, CommandContext& ctx) {
  if (e.kind() == storage::StorageError::Kind::kReplaced) {
    // Whatever is at the path now is someone else's file: nothing is written to it, and the
    // scan cannot be resumed from it.
    ctx.err << fmt::format(
        "palpate: scan {} stopped with the tip retracted; the file now at {} was left as it is, and "
        "the scan's records went with the file that was moved away or removed\n",
        scan_id, db_path);
    return kExitStorage;
  }
  if (!marked) {
    ctx.err << fmt::format(
        "palpate: scan {} could not be marked interrupted; it shows as interrupted once this "
        "process has ended\n",
        scan_id);
  }
  ctx.err << fmt::format("palpate: scan {} interrupted; continue with: palpate scan --resume {} --db {}\n",
                         scan_id, scan_id, db_path);
  return kExitStorage;
}

}  // namespace palp::cli

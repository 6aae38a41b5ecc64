#pragma once
// How a scan database is opened, for every backend (storage/database.hpp says what each mode
// means for an SQLite file and for a PostgreSQL database).

#include <chrono>

namespace palp::storage {

struct OpenOptions {
  enum class Mode {
    kCreateOrMigrate,  // create the file if absent; migrate an older schema (scan, map)
    kExisting,         // the file must exist; migrate an older schema
    kReadOnly,         // the file must exist at the current or an older version; no writes
    kRead,             // reading commands (scans, show, export): see Database::open
  };
  Mode mode = Mode::kCreateOrMigrate;
  // SQLite: how long to wait for another connection's lock. PostgreSQL: the connect timeout
  // when the URI gives none.
  std::chrono::milliseconds busy_timeout{5000};
  // SQLite only. false: synchronous=NORMAL (WAL): every committed transaction survives a
  // process crash (kill -9); a power cut may lose the last few. true: synchronous=FULL, one
  // fsync per commit, also safe against power loss. (A PostgreSQL commit is durable on the
  // server as its configuration says.)
  bool sync_full = false;
};

// The schema version this build writes and understands, on every backend. Each backend keeps
// its own ordered migrations up to it (PostgreSQL starts at version 9, the first it knew).
inline constexpr int kSchemaVersion = 11;

}  // namespace palp::storage

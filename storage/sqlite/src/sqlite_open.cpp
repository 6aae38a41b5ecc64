#include "palp/storage/sqlite/sqlite_database.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <optional>
#include <system_error>

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>
#include <fmt/format.h>

#include "database_identity.hpp"
#include "palp/storage/storage_error.hpp"
#include "schema.hpp"
#include "sqlite_connection.hpp"
#include "sqlite_errors.hpp"

namespace palp::storage {

namespace fs = std::filesystem;
using sqlite::latest_schema_version;

namespace {

using Kind = StorageError::Kind;

// Every SQLite 3 database file starts with these 16 bytes.
constexpr char kSqliteMagic[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f',
                                   'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};

int pragma_int(SQLite::Database& db, const char* pragma) {
  return db.execAndGet(std::string("PRAGMA ") + pragma).getInt();
}

// True when the file looks like an SQLite database (or is empty: SQLite treats a
// zero-length file as an empty database). Throws StorageError for anything else.
bool check_sqlite_header(const fs::path& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) {
    throw StorageError(Kind::kOther, path.string(), SQLITE_CANTOPEN, SQLITE_CANTOPEN,
                       fmt::format("{}: cannot read: {}", path.string(), ec.message()));
  }
  if (size == 0) return false;
  std::ifstream in(path, std::ios::binary);
  std::array<char, 16> head{};
  in.read(head.data(), head.size());
  if (in.gcount() != static_cast<std::streamsize>(head.size()) ||
      std::memcmp(head.data(), kSqliteMagic, sizeof kSqliteMagic) != 0) {
    throw StorageError(Kind::kNotADatabase, path.string(), SQLITE_NOTADB, SQLITE_NOTADB,
                       fmt::format("{}: not an SQLite database (left untouched)", path.string()));
  }
  return true;
}

// The application_id field of an SQLite header (bytes 68..71, big-endian).
std::uint32_t header_application_id(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 72> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  if (in.gcount() != static_cast<std::streamsize>(head.size())) return 0;
  return (std::uint32_t{head[68]} << 24) | (std::uint32_t{head[69]} << 16) | (std::uint32_t{head[70]} << 8) |
         std::uint32_t{head[71]};
}

// A process killed inside a write transaction in rollback-journal mode (creating a new file
// is one) leaves a hot journal beside the file. Only a connection that may write can roll it
// back, and until then every read-only look fails. So when the file is ours (palpate's
// application_id, or none yet: a file being created), open it read-write once and let SQLite
// roll the journal back; a foreign file is left as it is.
void roll_back_hot_journal(const fs::path& path, const OpenOptions& options) {
  fs::path journal = path;
  journal += "-journal";
  std::error_code ec;
  if (!fs::exists(journal, ec) || fs::file_size(journal, ec) == 0 || ec) return;
  const std::uint32_t id = header_application_id(path);
  if (id != 0 && id != static_cast<std::uint32_t>(kApplicationId)) return;
  const std::string p = path.string();
  try {
    SQLite::Database rw(p, SQLite::OPEN_READWRITE);
    rw.setBusyTimeout(static_cast<int>(options.busy_timeout.count()));
    rw.exec("SELECT count(*) FROM sqlite_master");
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, p, "rolling back an unfinished transaction (hot journal)");
  }
}

fs::path folder_of(const fs::path& path) {
  return path.parent_path().empty() ? fs::path(".") : path.parent_path();
}

// Why a write to the database would be refused by the medium or the permissions, or nothing.
// SQLite writes the file and, beside it, a new file, a WAL database's -wal and -shm files and
// any journal: so the folder must be writable too. access() also answers for a read-only file
// system and an immutable file, which bind root as well. A folder that does not exist is left
// to SQLite to report.
std::optional<std::string> why_unwritable(const fs::path& path, bool exists) {
  const fs::path folder = folder_of(path);
  if (::access(folder.c_str(), W_OK | X_OK) != 0 && errno != ENOENT) {
    return fmt::format("its folder {} is read-only ({})", folder.string(), std::strerror(errno));
  }
  if (exists && ::access(path.c_str(), W_OK) != 0) {
    return fmt::format("the file is read-only ({})", std::strerror(errno));
  }
  return std::nullopt;
}

[[noreturn]] void throw_read_only(const std::string& path, const std::string& why) {
  throw StorageError(Kind::kReadOnly, path, SQLITE_READONLY, SQLITE_READONLY,
                     fmt::format("{}: cannot write the database: {}", path, why));
}

bool non_empty_file(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec) && fs::file_size(path, ec) > 0 && !ec;
}

// "file:/abs/path?immutable=1", every byte outside [A-Za-z0-9/._~-] percent-encoded.
std::string immutable_uri(const fs::path& path) {
  std::string uri = "file:";
  for (const unsigned char c : fs::absolute(path).string()) {
    if (std::isalnum(c) || c == '/' || c == '.' || c == '_' || c == '~' || c == '-') {
      uri += static_cast<char>(c);
    } else {
      uri += fmt::format("%{:02X}", static_cast<unsigned>(c));
    }
  }
  return uri + "?immutable=1";
}

// A read-only connection. A WAL database needs its -shm file, which SQLite cannot create in a
// read-only folder; a closed database there (no -wal left to replay) is then read as immutable:
// nothing on such a medium can change it.
std::unique_ptr<SQLite::Database> open_read_only(const fs::path& path) {
  const std::string p = path.string();
  fs::path wal = path;
  wal += "-wal";
  const bool folder_writable = ::access(folder_of(path).c_str(), W_OK | X_OK) == 0;
  if (!folder_writable && !non_empty_file(wal)) {
    return std::make_unique<SQLite::Database>(immutable_uri(path), SQLite::OPEN_READONLY | SQLite::OPEN_URI);
  }
  return std::make_unique<SQLite::Database>(p, SQLite::OPEN_READONLY);
}

// Read-only look at an existing file, before anything may write to it.
struct Inspection {
  int application_id = 0;
  int user_version = 0;
  bool has_tables = false;
};

Inspection inspect(const fs::path& path, const OpenOptions& options) {
  const std::string p = path.string();
  try {
    const std::unique_ptr<SQLite::Database> connection = open_read_only(path);
    SQLite::Database& ro = *connection;
    ro.setBusyTimeout(static_cast<int>(options.busy_timeout.count()));
    Inspection info;
    info.application_id = pragma_int(ro, "application_id");
    info.user_version = pragma_int(ro, "user_version");
    info.has_tables = ro.execAndGet("SELECT count(*) FROM sqlite_master").getInt() > 0;
    if (info.application_id != kApplicationId && info.has_tables) {
      throw StorageError(Kind::kNotADatabase, p, SQLITE_NOTADB, SQLITE_NOTADB,
                         fmt::format("{}: an SQLite file but not a palpate database "
                                     "(application_id {:#x}); left untouched",
                                     p, static_cast<unsigned>(info.application_id)));
    }
    if (info.user_version > latest_schema_version()) {
      throw StorageError(Kind::kNewerVersion, p, SQLITE_OK, SQLITE_OK,
                         fmt::format("{}: schema version {} is newer than this palpate knows ({}); "
                                     "use a newer palpate (file left untouched)",
                                     p, info.user_version, latest_schema_version()));
    }
    const std::string check = ro.execAndGet("PRAGMA quick_check(1)").getString();
    if (check != "ok") {
      throw StorageError(Kind::kCorrupt, p, SQLITE_CORRUPT, SQLITE_CORRUPT,
                         fmt::format("{}: database is malformed ({}); left untouched", p, check));
    }
    return info;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, p, "checking the database");
  }
}

void configure_connection(SQLite::Database& db, const OpenOptions& options, bool writable) {
  db.setBusyTimeout(static_cast<int>(options.busy_timeout.count()));
  db.exec("PRAGMA foreign_keys = ON");
  if (!writable) return;
  // Fail now, clearly, if another process holds the write lock beyond the busy timeout
  // (switching the journal mode would otherwise just report the old mode).
  db.exec("BEGIN IMMEDIATE");
  db.exec("COMMIT");
  const std::string mode = db.execAndGet("PRAGMA journal_mode = WAL").getString();
  if (mode != "wal") {
    throw StorageError(Kind::kOther, db.getFilename(), SQLITE_OK, SQLITE_OK,
                       fmt::format("{}: cannot switch to WAL journaling (got '{}')", db.getFilename(), mode));
  }
  db.exec(options.sync_full ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL");
}

}  // namespace

namespace sqlite {
int latest_schema_version() { return static_cast<int>(detail::migrations().size()); }
}  // namespace sqlite

void migrate(SQLite::Database& db, const std::string& path, int target) {
  const auto& steps = detail::migrations();
  if (target < 0 || target > static_cast<int>(steps.size())) {
    throw std::invalid_argument(
        fmt::format("migrate: target version {} outside [0, {}]", target, steps.size()));
  }
  try {
    // One transaction for every step, taken before the version is read: a crash leaves the
    // old schema or the new one, never a half-made file, and two processes opening the same
    // file cannot both apply a step.
    SQLite::Transaction txn(db, SQLite::TransactionBehavior::IMMEDIATE);
    const int current = pragma_int(db, "user_version");
    if (current >= target) return;  // txn rolls back: nothing to do
    for (int version = current; version < target; ++version) {
      db.exec(std::string(steps[static_cast<std::size_t>(version)]));
    }
    db.exec(fmt::format("PRAGMA user_version = {}", target));
    txn.commit();
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, path, "migrating the schema");
  }
}

namespace {

// An empty palpate database in memory: what an empty file (or one without a table) reads as.
std::unique_ptr<SQLite::Database> empty_database(const std::string& path) {
  auto db = std::make_unique<SQLite::Database>(":memory:", SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
  migrate(*db, path, latest_schema_version());
  return db;
}

}  // namespace

namespace sqlite {

namespace {

Opened opened(std::unique_ptr<SQLite::Database> db, const fs::path& path, bool read_only) {
  Opened out;
  out.connection = std::make_unique<detail::SqliteConnection>(std::move(db), path.string(), read_only);
  out.read_only = read_only;
  return out;
}

Opened open_for_reading(const fs::path& path, const OpenOptions& options) {
  const std::string p = path.string();
  const std::optional<std::string> unwritable = why_unwritable(path, true);
  Inspection info;
  bool fresh = true;  // a zero-length file is an empty database to SQLite
  if (!unwritable) roll_back_hot_journal(path, options);
  if (check_sqlite_header(path)) {
    info = inspect(path, options);
    fresh = !info.has_tables && info.user_version == 0;
  }
  try {
    if (fresh) return opened(empty_database(p), path, true);
    if (!unwritable) {
      // Where the file can be written it is opened as a writer would (an older schema is
      // migrated), so that the last connection to close checkpoints the WAL and removes it.
      OpenOptions existing = options;
      existing.mode = OpenOptions::Mode::kExisting;
      return open(path, existing);
    }
    if (info.user_version < latest_schema_version()) {
      throw_read_only(p, fmt::format("{}, and its schema version {} needs migrating to {}", *unwritable,
                                     info.user_version, latest_schema_version()));
    }
    auto db = open_read_only(path);
    configure_connection(*db, options, false);
    return opened(std::move(db), path, true);
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, p, "opening the database");
  }
}

}  // namespace

Opened open(const fs::path& path, const OpenOptions& options) {
  const std::string p = path.string();
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  bool fresh = !exists;
  if (!exists) {
    if (options.mode != OpenOptions::Mode::kCreateOrMigrate) {
      throw StorageError(Kind::kNotFound, p, SQLITE_CANTOPEN, SQLITE_CANTOPEN,
                         fmt::format("{}: no such database", p));
    }
  }
  if (exists && options.mode == OpenOptions::Mode::kRead) return open_for_reading(path, options);
  if (options.mode != OpenOptions::Mode::kReadOnly) {
    if (const auto why = why_unwritable(path, exists)) throw_read_only(p, *why);
  }
  if (exists) {
    roll_back_hot_journal(path, options);
    fresh = true;  // a zero-length file is an empty database to SQLite
    if (check_sqlite_header(path)) {
      const Inspection info = inspect(path, options);
      fresh = !info.has_tables && info.user_version == 0;
    }
    if (fresh && options.mode != OpenOptions::Mode::kCreateOrMigrate) {
      throw StorageError(Kind::kNotADatabase, p, SQLITE_NOTADB, SQLITE_NOTADB,
                         fmt::format("{}: an empty file, not a palpate database", p));
    }
  }

  const bool read_only = options.mode == OpenOptions::Mode::kReadOnly;
  // An existing file is never opened with OPEN_CREATE: if it vanished meanwhile we fail
  // rather than make a new one somewhere the caller did not expect.
  const int flags = read_only ? SQLite::OPEN_READONLY
                    : exists  ? SQLite::OPEN_READWRITE
                              : SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE;
  try {
    auto db = read_only ? open_read_only(path) : std::make_unique<SQLite::Database>(p, flags);
    configure_connection(*db, options, !read_only);
    if (read_only) {
      const int version = pragma_int(*db, "user_version");
      if (version != latest_schema_version()) {
        throw StorageError(Kind::kOther, p, SQLITE_OK, SQLITE_OK,
                           fmt::format("{}: schema version {} needs migrating to {}; open it "
                                       "for writing once",
                                       p, version, latest_schema_version()));
      }
    } else {
      migrate(*db, p, latest_schema_version());
    }
    return opened(std::move(db), path, read_only);
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, p, fresh ? "creating the database" : "opening the database");
  }
}

void check_writable(const fs::path& path) {
  std::error_code ec;
  if (const auto why = why_unwritable(path, fs::exists(path, ec))) throw_read_only(path.string(), *why);
}

}  // namespace sqlite

}  // namespace palp::storage

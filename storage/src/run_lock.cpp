#include "palp/storage/run_lock.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

#include <fmt/format.h>

#include "lock_files.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/postgres/pg_database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/error.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::storage {
namespace {

// One fixed-size text record per scan id: "pid N since T\n", padded with spaces.
constexpr off_t kRecordBytes = 96;

off_t record_offset(std::int64_t scan_id) { return static_cast<off_t>(scan_id) * kRecordBytes; }

struct flock record_lock(short type, std::int64_t scan_id) {
  struct flock l {};
  l.l_type = type;
  l.l_whence = SEEK_SET;
  l.l_start = record_offset(scan_id);
  l.l_len = kRecordBytes;
  l.l_pid = 0;  // required by F_OFD_*
  return l;
}

RunLockHolder read_record(int fd, std::int64_t scan_id) {
  char buffer[kRecordBytes + 1] = {};
  const ssize_t n = ::pread(fd, buffer, kRecordBytes, record_offset(scan_id));
  RunLockHolder h;
  if (n <= 0) return h;
  const std::string_view text(buffer, static_cast<std::size_t>(n));
  long pid = 0;
  char since[64] = {};
  if (std::sscanf(std::string(text).c_str(), "pid %ld since %63s", &pid, since) == 2) {
    h.pid = pid;
    h.since = since;
  }
  return h;
}

StorageError lock_error(const std::string& path, const std::string& what) {
  return StorageError(StorageError::Kind::kOther, path, 0, 0,
                      fmt::format("{}: {}: {}", path, what, std::strerror(errno)));
}

// The lock file's name: the database file's device and inode, so that every name of one
// file (a symlink, a hard link, a relative path) meets the same lock. Nothing when the
// database cannot be looked at.
std::optional<std::string> lock_name(const std::string& db_path) {
  struct stat st {};
  if (::stat(db_path.c_str(), &st) != 0) return std::nullopt;
  return fmt::format("scan-db-{}-{}.lock", static_cast<unsigned long long>(st.st_dev),
                     static_cast<unsigned long long>(st.st_ino));
}

std::string existing_lock_name(const std::string& db_path) {
  auto name = lock_name(db_path);
  if (!name) throw lock_error(db_path, "cannot find the database file for its run lock");
  return *name;
}

// The advisory lock of a scan: two 32-bit keys, the schema's hash and the scan id, in the
// server's database of the connection. pg_locks shows such a lock with objsubid 2.
constexpr const char* kTryAdvisoryLock = "SELECT pg_try_advisory_lock(hashtext(current_schema()), ?)";
constexpr const char* kAdvisoryHolder =
    "SELECT a.application_name, to_char(a.backend_start AT TIME ZONE 'UTC', "
    "'YYYY-MM-DD\"T\"HH24:MI:SS.MS\"Z\"') FROM pg_locks l JOIN pg_stat_activity a ON a.pid = l.pid "
    "WHERE l.locktype = 'advisory' AND l.granted AND l.objsubid = 2 AND l.database = (SELECT oid FROM "
    "pg_database WHERE datname = current_database()) AND l.classid::bigint = "
    "(hashtext(current_schema())::bigint & 4294967295) AND l.objid::bigint = ?";

RunLockHolder holder_from(sql::Statement& st) {
  RunLockHolder h;
  long pid = 0;
  if (std::sscanf(st.column(0).text().c_str(), "palpate pid %ld", &pid) == 1) h.pid = pid;
  h.since = st.column(1).text();
  return h;
}

void check_lockable_scan_id(const std::string& target, std::int64_t scan_id) {
  if (scan_id < 0 || scan_id > 0x7FFFFFFF) {
    throw StorageError(StorageError::Kind::kOther, target, 0, 0,
                       fmt::format("{}: scan id {} has no run lock (outside a 32-bit key)", target, scan_id));
  }
}

std::optional<RunLockHolder> advisory_holder(sql::Connection& c, const std::string& target,
                                             std::int64_t scan_id) {
  try {
    sql::Statement st = c.prepare(kAdvisoryHolder);
    st.bind(1, scan_id);
    if (!st.step()) return std::nullopt;
    return holder_from(st);
  } catch (const sql::Error& e) {
    sql::rethrow(e, target, fmt::format("looking up who holds the run lock of scan {}", scan_id));
  }
}

}  // namespace

std::string ScanRunLock::lock_path(const std::string& db_path) {
  return detail::lock_directory() + "/" + existing_lock_name(db_path);
}

std::optional<ScanRunLock> ScanRunLock::try_acquire(const std::string& db_path, std::int64_t scan_id,
                                                    RunLockHolder* holder) {
  if (is_postgres_uri(db_path)) {
    const std::string target = postgres::display_name(db_path);
    check_lockable_scan_id(target, scan_id);
    std::unique_ptr<sql::Connection> session = postgres::connect(
        db_path, fmt::format("palpate pid {} scan {}", static_cast<long>(::getpid()), scan_id));
    bool taken = false;
    try {
      sql::Statement st = session->prepare(kTryAdvisoryLock);
      st.bind(1, scan_id);
      taken = st.step() && st.column(0).int64() == 1;
    } catch (const sql::Error& e) {
      sql::rethrow(e, target, fmt::format("taking the run lock of scan {}", scan_id));
    }
    if (taken) return ScanRunLock(std::move(session), scan_id);
    if (holder) *holder = advisory_holder(*session, target, scan_id).value_or(RunLockHolder{});
    return std::nullopt;
  }
  const std::string name = existing_lock_name(db_path);
  const std::string path = detail::lock_directory() + "/" + name;
  const int fd = detail::open_lock_file(name, true);
  if (fd < 0) {
    if (errno == ELOOP) throw lock_error(path, "the run lock is a symlink; refused");
    if (errno == EINVAL || errno == EISDIR)
      throw lock_error(path, "the run lock is not a regular file; refused");
    throw lock_error(path, "cannot open the run lock");
  }
  struct flock l = record_lock(F_WRLCK, scan_id);
  if (::fcntl(fd, F_OFD_SETLK, &l) != 0) {
    const int e = errno;
    if (e == EAGAIN || e == EACCES) {
      if (holder) *holder = read_record(fd, scan_id);
      ::close(fd);
      return std::nullopt;
    }
    ::close(fd);
    errno = e;
    throw lock_error(path, "cannot lock");
  }
  std::string record = fmt::format("pid {} since {}\n", static_cast<long>(::getpid()), utc_now_iso8601());
  record.resize(static_cast<std::size_t>(kRecordBytes) - 1, ' ');
  record.push_back('\n');
  if (::pwrite(fd, record.data(), record.size(), record_offset(scan_id)) !=
      static_cast<ssize_t>(record.size())) {
    ::close(fd);
    throw lock_error(path, "cannot write the run lock");
  }
  return ScanRunLock(fd, scan_id);
}

std::optional<RunLockHolder> ScanRunLock::holder(const std::string& db_path, std::int64_t scan_id) {
  if (is_postgres_uri(db_path)) {
    const std::string target = postgres::display_name(db_path);
    if (scan_id < 0 || scan_id > 0x7FFFFFFF) return std::nullopt;
    std::unique_ptr<sql::Connection> c = postgres::connect(db_path, "palpate run lock reader");
    return advisory_holder(*c, target, scan_id);
  }
  const auto name = lock_name(db_path);
  if (!name) return std::nullopt;
  const int fd = detail::open_lock_file(*name, false);
  if (fd < 0) return std::nullopt;
  struct flock l = record_lock(F_WRLCK, scan_id);
  std::optional<RunLockHolder> out;
  if (::fcntl(fd, F_OFD_GETLK, &l) == 0 && l.l_type != F_UNLCK) out = read_record(fd, scan_id);
  ::close(fd);
  return out;
}

ScanRunLock::ScanRunLock(int fd, std::int64_t scan_id) : fd_(fd), scan_id_(scan_id) {}
ScanRunLock::ScanRunLock(std::unique_ptr<sql::Connection> session, std::int64_t scan_id)
    : session_(std::move(session)), scan_id_(scan_id) {}

ScanRunLock::ScanRunLock(ScanRunLock&& other) noexcept
    : fd_(other.fd_), session_(std::move(other.session_)), scan_id_(other.scan_id_) {
  other.fd_ = -1;
}

ScanRunLock& ScanRunLock::operator=(ScanRunLock&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = other.fd_;
    session_ = std::move(other.session_);
    scan_id_ = other.scan_id_;
    other.fd_ = -1;
  }
  return *this;
}

ScanRunLock::~ScanRunLock() { release(); }

void ScanRunLock::release() {
  if (session_) {
    // Let go at once: the server would drop it with the connection too, but only once it has
    // noticed the connection end, after this returns.
    try {
      sql::Statement st = session_->prepare("SELECT pg_advisory_unlock(hashtext(current_schema()), ?)");
      st.bind(1, scan_id_);
      st.step();
    } catch (const sql::Error&) {  // NOLINT(bugprone-empty-catch)
      // A connection already lost holds nothing any more.
    }
    session_.reset();
  }
  if (fd_ < 0) return;
  // Blank the record first, so that a reader never names a process that has let go.
  const std::string blank(static_cast<std::size_t>(kRecordBytes), ' ');
  [[maybe_unused]] const ssize_t n = ::pwrite(fd_, blank.data(), blank.size(), record_offset(scan_id_));
  ::close(fd_);  // drops the OFD lock
  fd_ = -1;
}

ScanStatus live_status(const std::string& db_path, const ScanRecord& scan) {
  if (scan.status != ScanStatus::kRunning) return scan.status;
  return ScanRunLock::holder(db_path, scan.id) ? ScanStatus::kRunning : ScanStatus::kInterrupted;
}

}  // namespace palp::storage

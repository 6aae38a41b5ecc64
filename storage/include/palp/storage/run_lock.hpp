#pragma once
// The run lock of a scan: the process that drives a scan's devices holds it, so a second
// `palpate scan --resume` of the same scan is refused instead of commanding the same stage.
//
// One lock file per database file, in palpate's lock folder (lock_files.hpp: $PALPATE_LOCK_DIR,
// else /run/lock/palpate) and named by the database file's device and inode, so that a symlink
// or a hard link to the database meets the same lock. It holds one record per scan id: an
// open-file-description lock (fcntl F_OFD_SETLK) on the record's byte range, and in it the
// holder's pid and start time. The lock file is never opened through a symlink, and a name
// that is not a regular file is refused. The kernel drops the lock when the holder exits, however
// it ends (kill -9, a crash, a lost power supply of the host aside), so a dead process never
// holds a scan. A scan whose status says `running` but whose record is not locked was left
// by a process that died: readers show it as interrupted, and a resume takes it over.
//
// On a PostgreSQL database the lock is a session advisory lock of the server, keyed by the
// schema and the scan id, held on a connection of its own that the lock keeps open: the server
// drops it when that connection ends, however the holder ends (a lost network too, once the
// server notices). The holder's pid travels in the connection's application_name.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "palp/storage/records.hpp"

namespace palp::storage {

namespace sql {
class Connection;
}

struct RunLockHolder {
  long pid = 0;       // 0 if the holder has not written its record yet
  std::string since;  // UTC ISO 8601, as the scans table stores times
};

class ScanRunLock {
 public:
  // `db_path` is the database's target: a file's path or a PostgreSQL URI.
  // Takes scan `scan_id`'s lock for this process, or returns nothing and fills `holder`
  // when another process (or another lock in this one) holds it. Throws StorageError
  // naming the lock file when the database cannot be found, or the lock file is a symlink,
  // not a regular file, or cannot be created or locked for another reason.
  static std::optional<ScanRunLock> try_acquire(const std::string& db_path, std::int64_t scan_id,
                                                RunLockHolder* holder);
  // Who holds scan `scan_id`'s lock, if anyone. Never creates the lock file; a file that
  // cannot be read answers "nobody known".
  static std::optional<RunLockHolder> holder(const std::string& db_path, std::int64_t scan_id);
  // "<lock folder>/scan-db-<device>-<inode>.lock" of the database file. Throws StorageError
  // when the database cannot be found. (A file's lock only: a PostgreSQL lock has no file.)
  static std::string lock_path(const std::string& db_path);

  ScanRunLock(ScanRunLock&& other) noexcept;
  ScanRunLock& operator=(ScanRunLock&& other) noexcept;
  ScanRunLock(const ScanRunLock&) = delete;
  ScanRunLock& operator=(const ScanRunLock&) = delete;
  ~ScanRunLock();  // releases the lock

 private:
  ScanRunLock(int fd, std::int64_t scan_id);
  ScanRunLock(std::unique_ptr<sql::Connection> session, std::int64_t scan_id);
  void release();
  int fd_ = -1;
  std::unique_ptr<sql::Connection> session_;  // holds the advisory lock while open
  std::int64_t scan_id_ = 0;
};

// The status to show and act on: `running` only while a process holds the scan's run lock,
// else `interrupted` (the process that ran it ended without marking it).
ScanStatus live_status(const std::string& db_path, const ScanRecord& scan);

}  // namespace palp::storage

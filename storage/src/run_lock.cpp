#include "palp/storage/run_lock.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

#include <fmt/format.h>

#include "lock_files.hpp"
#include "palp/storage/repository.hpp"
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

}  // namespace

std::string ScanRunLock::lock_path(const std::string& db_path) {
  return detail::lock_directory() + "/" + existing_lock_name(db_path);
}

std::optional<ScanRunLock> ScanRunLock::try_acquire(const std::string& db_path, std::int64_t scan_id,
                                                    RunLockHolder* holder) {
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

ScanRunLock::ScanRunLock(ScanRunLock&& other) noexcept : fd_(other.fd_), scan_id_(other.scan_id_) {
  other.fd_ = -1;
}

ScanRunLock& ScanRunLock::operator=(ScanRunLock&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = other.fd_;
    scan_id_ = other.scan_id_;
    other.fd_ = -1;
  }
  return *this;
}

ScanRunLock::~ScanRunLock() { release(); }

void ScanRunLock::release() {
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

#include "lock_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

namespace palp::storage::detail {

std::string lock_directory() {
  if (const char* own = std::getenv("PALPATE_LOCK_DIR"); own != nullptr && *own != '\0') {
    ::mkdir(own, 0700);
    return own;
  }
  struct stat st {};
  const bool run_lock = ::stat("/run/lock", &st) == 0 && S_ISDIR(st.st_mode);
  const std::string dir = run_lock ? "/run/lock/palpate" : "/tmp/palpate-locks";
  // Another account's lock files must be creatable in it: as /run/lock itself.
  if (::mkdir(dir.c_str(), 0700) == 0) ::chmod(dir.c_str(), 01777);
  return dir;
}

int open_lock_file(const std::string& name, bool create) {
  const std::string dir = lock_directory();
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (dir_fd < 0) return -1;
  // O_NONBLOCK: a FIFO planted at the name must not block the open.
  const int flags = (create ? O_RDWR | O_CREAT : O_RDONLY) | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC;
  const int fd = ::openat(dir_fd, name.c_str(), flags, 0666);
  const int open_errno = errno;
  ::close(dir_fd);
  if (fd < 0) {
    errno = open_errno;
    return -1;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    errno = EINVAL;
    return -1;
  }
  // Another account locks it too (a write lock needs a writable descriptor): past the umask.
  if (create && st.st_uid == ::geteuid() && (st.st_mode & 0777) != 0666) ::fchmod(fd, 0666);
  return fd;
}

}  // namespace palp::storage::detail

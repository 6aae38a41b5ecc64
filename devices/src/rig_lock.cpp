#include "palp/devices/rig_lock.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

namespace palp::devices {
namespace {

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  std::array<char, 32> text{};
  std::strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text.data();
}

// "palpate scan": the program's name and its first argument, printable characters only.
std::string own_command() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string raw{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::string out;
  int words = 0;
  std::size_t start = 0;
  while (start < raw.size() && words < 2) {
    const std::size_t end = raw.find('\0', start);
    std::string word = raw.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (words == 0) word = word.substr(word.find_last_of('/') + 1);
    for (char& c : word)
      if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7e) c = '?';
    if (!out.empty()) out += ' ';
    out += word;
    ++words;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out.empty() ? "unknown" : out;
}

RigLockHolder read_holder(int fd) {
  std::array<char, 512> buffer{};
  const ssize_t n = ::pread(fd, buffer.data(), buffer.size() - 1, 0);
  RigLockHolder h;
  if (n <= 0) return h;
  const std::string text(buffer.data(), static_cast<std::size_t>(n));
  // "pid N since T command C...\n"
  long pid = 0;
  std::array<char, 64> since{};
  int consumed = 0;
  if (std::sscanf(text.c_str(), "pid %ld since %63s command %n", &pid, since.data(), &consumed) >= 2 &&
      consumed > 0) {
    h.pid = pid;
    h.since = since.data();
    h.command = text.substr(static_cast<std::size_t>(consumed));
    while (!h.command.empty() && (h.command.back() == '\n' || h.command.back() == ' ')) h.command.pop_back();
  }
  return h;
}

// Opens the lock file `name` in the lock folder, never through a symlink; -1 with errno set,
// EINVAL for a name that is not a regular file.
int open_lock_file(const std::string& name, bool create) {
  const std::string dir = RigLock::directory();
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
  // Another account takes it too and writes its record in it: past the umask.
  if (create && st.st_uid == ::geteuid() && (st.st_mode & 0777) != 0666) ::fchmod(fd, 0666);
  return fd;
}

}  // namespace

std::string RigLock::directory() {
  if (const char* own = std::getenv("PALPATE_LOCK_DIR"); own != nullptr && *own != '\0') {
    ::mkdir(own, 0700);
    return own;
  }
  struct stat st {};
  const bool run_lock = ::stat("/run/lock", &st) == 0 && S_ISDIR(st.st_mode);
  const std::string dir = run_lock ? "/run/lock/palpate" : "/tmp/palpate-locks";
  // Another account's locks must be creatable in it: sticky and world-writable, as /run/lock.
  if (::mkdir(dir.c_str(), 0700) == 0) ::chmod(dir.c_str(), 01777);
  return dir;
}

std::optional<std::string> RigLock::serial_key(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  if (S_ISCHR(st.st_mode)) return fmt::format("serial-{}-{}", major(st.st_rdev), minor(st.st_rdev));
  return fmt::format("serial-file-{}-{}", static_cast<unsigned long long>(st.st_dev),
                     static_cast<unsigned long long>(st.st_ino));
}

std::string RigLock::tcp_key(const std::string& host, std::uint16_t port) {
  std::string address = host;
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (::getaddrinfo(host.c_str(), nullptr, &hints, &found) == 0 && found != nullptr) {
    std::array<char, NI_MAXHOST> text{};
    if (::getnameinfo(found->ai_addr, found->ai_addrlen, text.data(), text.size(), nullptr, 0,
                      NI_NUMERICHOST) == 0)
      address = text.data();
    ::freeaddrinfo(found);
  }
  for (char& c : address)
    if (c == '/' || c == ':' || c == '%') c = '_';  // a file name ("::1" too)
  return fmt::format("tcp-{}-{}", address, port);
}

Expected<RigLock> RigLock::acquire(const std::string& key, const std::string& device,
                                   const std::string& address) {
  const std::string path = directory() + "/" + key + ".lock";
  const int fd = open_lock_file(key + ".lock", true);
  if (fd < 0) {
    const int e = errno;
    const std::string why = e == ELOOP                   ? "it is a symlink; refused"
                            : e == EINVAL || e == EISDIR ? "it is not a regular file; refused"
                                                         : std::strerror(e);
    return make_error(DeviceErrorKind::kConnectFailed, device,
                      fmt::format("{}: cannot take the rig lock {}: {} (the lock folder is set by "
                                  "PALPATE_LOCK_DIR)",
                                  address, path, why));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    if (e == EWOULDBLOCK) {
      const RigLockHolder h = read_holder(fd);
      ::close(fd);
      const std::string who = h.pid > 0 ? fmt::format("pid {} ({}) since {}", h.pid, h.command, h.since)
                                        : std::string("another process");
      return make_error(DeviceErrorKind::kInUse, device,
                        fmt::format("{} is being driven by {}; one process drives a device at a time "
                                    "(rig lock {})",
                                    address, who, path));
    }
    ::close(fd);
    return make_error(DeviceErrorKind::kConnectFailed, device,
                      fmt::format("{}: cannot lock the rig lock {}: {}", address, path, std::strerror(e)));
  }
  const std::string record =
      fmt::format("pid {} since {} command {}\n", static_cast<long>(::getpid()), utc_now(), own_command());
  if (::ftruncate(fd, 0) != 0 ||
      ::pwrite(fd, record.data(), record.size(), 0) != static_cast<ssize_t>(record.size())) {
    const int e = errno;
    ::close(fd);
    return make_error(DeviceErrorKind::kConnectFailed, device,
                      fmt::format("{}: cannot write the rig lock {}: {}", address, path, std::strerror(e)));
  }
  return RigLock(fd);
}

std::optional<RigLockHolder> RigLock::holder(const std::string& key) {
  const int fd = open_lock_file(key + ".lock", false);
  if (fd < 0) return std::nullopt;
  std::optional<RigLockHolder> out;
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK) out = read_holder(fd);
  }
  ::close(fd);  // drops the shared lock if it was taken
  return out;
}

RigLock::RigLock(RigLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

RigLock& RigLock::operator=(RigLock&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

RigLock::~RigLock() { release(); }

void RigLock::release() {
  if (fd_ < 0) return;
  // Emptied first, so that a reader never names a process that has let go.
  [[maybe_unused]] const int truncated = ::ftruncate(fd_, 0);
  ::close(fd_);  // drops the flock
  fd_ = -1;
}

}  // namespace palp::devices

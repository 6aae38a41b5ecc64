#include "palp/mapping/field/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace palp::field::detail {

namespace {

// "<name>.<pid>.tmp" beside the target: two processes writing the same map never share one.
std::filesystem::path temporary_path(const std::filesystem::path& path) {
  std::filesystem::path tmp = path;
  tmp += fmt::format(".{}.tmp", ::getpid());
  return tmp;
}

[[noreturn]] void fail(const std::filesystem::path& path, std::string_view what, int error,
                       const std::filesystem::path& tmp) {
  ::unlink(tmp.c_str());
  throw std::runtime_error(fmt::format("cannot write {} {}: {}", what, path.string(), std::strerror(error)));
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes, std::string_view what) {
  const std::filesystem::path tmp = temporary_path(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int error = errno;
    // Nothing was created; a file of that name from elsewhere is not ours to remove.
    throw std::runtime_error(
        fmt::format("cannot write {} {}: {}", what, path.string(), std::strerror(error)));
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ::ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : EIO;
      ::close(fd);
      fail(path, what, error, tmp);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) fail(path, what, errno, tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail(path, what, errno, tmp);
}

}  // namespace palp::field::detail

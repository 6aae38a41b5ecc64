#include "palp/console/config_folder.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

namespace palp::console {
namespace {

bool is_config_name(const std::string& name) {
  constexpr std::string_view kSuffix = ".toml";
  if (name.size() <= kSuffix.size() || name.front() == '.') return false;
  if (name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

// A descriptor closed when it goes out of scope.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

// A file that lies in the folder: the entry itself is a regular file (not a symlink, which
// could lead anywhere) with no other name (a hard link could be a file from elsewhere).
bool lies_in_folder(const struct stat& st) { return S_ISREG(st.st_mode) && st.st_nlink == 1; }

}  // namespace

ConfigFolder::ConfigFolder(std::filesystem::path dir) : dir_(std::move(dir)) {}

std::vector<std::string> ConfigFolder::list() const {
  std::vector<std::string> names;
  if (!configured()) return names;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    std::string name = it->path().filename().string();
    struct stat st {};
    if (is_config_name(name) && ::lstat(it->path().c_str(), &st) == 0 && lies_in_folder(st))
      names.push_back(std::move(name));
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::optional<std::string> ConfigFolder::read(const std::string& name) const {
  const auto names = list();
  if (std::find(names.begin(), names.end(), name) == names.end()) return std::nullopt;
  const std::filesystem::path file = dir_ / name;
  const auto fail = [&](const std::string& why) {
    return std::runtime_error(fmt::format("{}: {}", file.string(), why));
  };
  // Opened without following a link, and checked again on the descriptor: an entry swapped
  // for a symlink after the listing is not followed.
  const Fd folder(::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (folder.get() < 0) throw fail(std::strerror(errno));
  const Fd in(::openat(folder.get(), name.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC));
  if (in.get() < 0) {
    if (errno == ELOOP) return std::nullopt;  // a symlink now
    throw fail(std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(in.get(), &st) != 0) throw fail(std::strerror(errno));
  if (!lies_in_folder(st)) return std::nullopt;
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxConfigFileBytes)
    throw std::runtime_error(fmt::format("{}: {} bytes, more than a configuration may have ({})", name,
                                         st.st_size, kMaxConfigFileBytes));
  std::string text;
  char chunk[8192];
  while (true) {
    const ssize_t n = ::read(in.get(), chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw fail(std::strerror(errno));
    if (n == 0) break;
    text.append(chunk, static_cast<std::size_t>(n));
    if (text.size() > kMaxConfigFileBytes)
      throw std::runtime_error(
          fmt::format("{}: more than a configuration may have ({} bytes)", name, kMaxConfigFileBytes));
  }
  return text;
}

}  // namespace palp::console

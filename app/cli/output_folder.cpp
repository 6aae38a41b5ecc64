#include "output_folder.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include <fmt/format.h>

#include "command_context.hpp"

namespace palp::cli {

void check_output_file(const std::string& flag, const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  std::error_code ec;
  const fs::file_status status = fs::status(folder, ec);
  if (!fs::exists(status))
    throw UsageError(fmt::format("{}: folder '{}' does not exist", flag, folder.string()));
  if (!fs::is_directory(status))
    throw UsageError(fmt::format("{}: '{}' is not a folder", flag, folder.string()));
  // access() also answers for a read-only file system and an immutable folder, which bind root.
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    const int error = errno;
    throw UsageError(
        fmt::format("{}: folder '{}' is not writable ({})", flag, folder.string(), std::strerror(error)));
  }
  if (fs::is_directory(fs::status(file, ec))) {
    throw UsageError(fmt::format("{}: '{}' is a folder, not a file", flag, file.string()));
  }
}

}  // namespace palp::cli

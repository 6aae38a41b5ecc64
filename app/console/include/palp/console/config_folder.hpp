#pragma once
// The folder of scan configurations the console offers to pick from (`palpate serve
// --configs DIR`). A request names a configuration only by a file name from this folder's
// listing, never by a path: a name that is not listed (a '/', a '..', a hidden file, another
// extension) is not found.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace palp::console {

inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{1} << 20;

class ConfigFolder {
 public:
  ConfigFolder() = default;  // none configured: nothing listed
  explicit ConfigFolder(std::filesystem::path dir);

  bool configured() const { return !dir_.empty(); }
  const std::filesystem::path& dir() const { return dir_; }
  // The regular files directly in the folder named NAME.toml (letters, digits, '.', '_', '-';
  // not starting with '.'), sorted. A symlink is not listed, wherever it leads, nor a file
  // with another name elsewhere (a hard link): only files that lie in the folder are.
  std::vector<std::string> list() const;
  // The text of a listed file, opened without following a symlink; nullopt when `name` is not
  // listed (or is no longer a file that lies in the folder). Throws std::runtime_error
  // naming the file when it is larger than kMaxConfigFileBytes or cannot be read.
  std::optional<std::string> read(const std::string& name) const;

 private:
  std::filesystem::path dir_;
};

}  // namespace palp::console

#include "palp/console/config_folder.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>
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

}  // namespace

ConfigFolder::ConfigFolder(std::filesystem::path dir) : dir_(std::move(dir)) {}

std::vector<std::string> ConfigFolder::list() const {
  std::vector<std::string> names;
  if (!configured()) return names;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    std::string name = it->path().filename().string();
    if (is_config_name(name) && it->is_regular_file(ec)) names.push_back(std::move(name));
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::optional<std::string> ConfigFolder::read(const std::string& name) const {
  const auto names = list();
  if (std::find(names.begin(), names.end(), name) == names.end()) return std::nullopt;
  const std::filesystem::path file = dir_ / name;
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: {}", file.string(), ec.message()));
  if (size > kMaxConfigFileBytes)
    throw std::runtime_error(fmt::format("{}: {} bytes, more than a configuration may have ({})", name, size,
                                         kMaxConfigFileBytes));
  std::ifstream in(file, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw std::runtime_error(fmt::format("{}: cannot be read", file.string()));
  return text;
}

}  // namespace palp::console

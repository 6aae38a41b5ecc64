#include "palp/config/config_file.hpp"

#include <fstream>
#include <sstream>

#include "palp/core/config_error.hpp"

namespace palp::config {

std::string read_config_file(const std::filesystem::path& path, std::string_view what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::ConfigError(path.string(), "cannot open the " + std::string(what));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw core::ConfigError(path.string(), "cannot read the " + std::string(what));
  return buffer.str();
}

}  // namespace palp::config

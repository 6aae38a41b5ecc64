#include "device_command.hpp"

#include <ostream>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"

namespace palp::cli {

devices::DeviceUri parse_uri_flag(const char* flag, const std::string& text) {
  try {
    return devices::parse_device_uri(text);
  } catch (const core::ConfigError& e) {
    throw UsageError(fmt::format("{} {}: {}", flag, text, e.reason()));
  }
}

rig::DeviceOpener command_opener(CommandContext& ctx, std::initializer_list<devices::DeviceUri> uris) {
  rig::DeviceOpener opener = rig::device_opener(uris, ctx.opener);
  if (opener.built_in_simulator()) {
    ctx.err << "palpate: using the built-in simulator (paper world, instant clock); its state is not kept "
               "between commands\n";
  }
  return opener;
}

}  // namespace palp::cli

#include "cli.hpp"

namespace palp::app {

// Placeholder until the issue that owns these subcommands lands.
void register_device_commands(CLI::App& /*app*/, CommandContext& /*ctx*/) {}

}  // namespace palp::app

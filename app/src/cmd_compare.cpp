#include "cli.hpp"

namespace palp::app {

// Placeholder until the adaptive strategy lands (issue 6).
void register_compare_command(CLI::App& /*app*/, CommandContext& /*ctx*/) {}

}  // namespace palp::app

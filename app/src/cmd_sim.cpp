#include "cli.hpp"

namespace palp::app {

// Placeholder until the simulator lands.
void register_sim_command(CLI::App& /*app*/, CommandContext& /*ctx*/) {}

}  // namespace palp::app

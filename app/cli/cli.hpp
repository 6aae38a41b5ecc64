#pragma once
// The palpate command line: one CLI11 app, its command groups registered from their own
// cmd_*.cpp files (commands.hpp) so that each group stays small.

#include <iosfwd>

#include "command_context.hpp"

namespace palp::devices {
class TransportOpener;
}

namespace palp::cli {

// Parses argv and runs the chosen subcommand; returns the process exit code. `opener`:
// see CommandContext::opener.
int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
        const devices::TransportOpener* opener = nullptr);

}  // namespace palp::cli

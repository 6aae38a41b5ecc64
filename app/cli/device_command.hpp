#pragma once
// What `palpate stage` (cmd_stage.cpp) and `palpate robot` (cmd_robot.cpp) share. Device
// failures: one line naming the device and the cause, exit 3. A target outside the travel
// the controller reports is refused before anything is sent (kLimit): the device is fine
// and the request is wrong, so that is a usage error, exit 2. `sim` URIs get a simulator
// of the paper's rig inside this one process (device_opener, from the rig room).

#include <initializer_list>
#include <memory>
#include <string>

#include "command_context.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/uri.hpp"
#include "palp/mapping/rig/device_opener.hpp"

namespace palp::cli {

inline constexpr const char* kExitCodesFooter =
    "Exit status: 0 done; 2 bad arguments, or a target outside the travel the controller reports (refused "
    "before anything is sent: the device is fine, the request is not); 3 device failure (unreachable, "
    "refused, "
    "timeout, error:N, alarm), one line naming the device and the cause.\n"
    "URI 'sim': a simulator of the paper's rig (the world of fixtures/sim_world.toml, instant clock) built "
    "into this "
    "one command; its state is NOT kept between commands. For a simulator that persists, run 'palpate sim' "
    "and "
    "pass the tcp:// URIs it prints.\n";

// A device URI flag; a malformed URI is a UsageError naming the flag.
devices::DeviceUri parse_uri_flag(const char* flag, const std::string& text);

// For the lifetime of one command: the opener of its device URIs (rig::device_opener): the
// embedding program's (ctx.opener) if it passed one, else a simulator of the command's own for
// `sim` URIs (said on ctx.err), else the default opener. Declare it before the devices: their
// transports must close before it goes.
rig::DeviceOpener command_opener(CommandContext& ctx, std::initializer_list<devices::DeviceUri> uris);

}  // namespace palp::cli

#pragma once
// What every command of the palpate command line shares: the exit codes, the context a
// command's callback sees, the errors that become an exit code, and small helpers.

#include <iosfwd>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "palp/devices/device_error.hpp"

namespace palp::devices {
class TransportOpener;
}

namespace palp::cli {

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;        // unexpected internal failure
inline constexpr int kExitUsage = 2;          // bad arguments or configuration
inline constexpr int kExitDevice = 3;         // unreachable device, timeout, alarm
inline constexpr int kExitStorage = 4;        // database newer, corrupt, locked or unwritable
inline constexpr int kExitInterrupted = 130;  // SIGINT

// What a subcommand callback sees. A callback writes results to `out`, diagnostics
// to `err`, and stores its exit code in `exit_code`.
struct CommandContext {
  std::ostream& out;
  std::ostream& err;
  int exit_code = kExitOk;
  // Opens the device URIs of `stage` and `robot`: an embedding program's (e.g. a test's
  // simulator), or null: serial:// and tcp://, and `sim` as a simulator built into the command.
  const devices::TransportOpener* opener = nullptr;
};

// Thrown by a command for bad input after CLI11's own parsing (e.g. a value out of
// range); run() prints it and exits with kExitUsage. The message names the flag.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown by a command when a device failed (unreachable, refused, timeout, error:N, alarm);
// run() prints one line naming the device and the cause and exits with kExitDevice. A target
// the controller's travel refuses before anything is sent (kLimit) is the request's fault,
// not the device's: kExitUsage, with `hint` naming the flags that set it.
class DeviceFailure : public std::runtime_error {
 public:
  explicit DeviceFailure(devices::DeviceError error, std::string hint = {});
  const devices::DeviceError& error() const { return error_; }
  const std::string& hint() const { return hint_; }

 private:
  devices::DeviceError error_;
  std::string hint_;
};

// The exit code of the exception being handled, after printing it to `err`: usage errors
// (UsageError, CLI11's, bad values reaching the model) 2, device failures 3, storage errors 4;
// anything else is a fault of palpate itself (a broken invariant such as a null transport),
// reported as an internal error with kExitFailure, never as the user's mistake.
int report_exception(std::ostream& err);

// The --db option's check: a database path is never empty (SQLite would take "" for a private
// temporary database, and nothing the user asked for would be read or kept).
CLI::Validator database_path_check();

// "1 point", "2 points": `count` and the noun, plural unless the count is one.
std::string counted(long long count, const std::string& singular, const std::string& plural = "");

}  // namespace palp::cli

#pragma once
// The signals that end a long-running command cleanly: SIGINT (Ctrl-C), SIGTERM (kill,
// systemd) and SIGHUP (the terminal or ssh session went away). While a StopSignalScope
// lives, each of them only sets a flag; the command polls it, stops its devices in a safe
// state and exits. The previous handlers come back when the scope ends.

#include <atomic>
#include <csignal>

namespace palp::cli {

class StopSignalScope {
 public:
  StopSignalScope();
  ~StopSignalScope();
  StopSignalScope(const StopSignalScope&) = delete;
  StopSignalScope& operator=(const StopSignalScope&) = delete;

  // True once one of the signals arrived (async-signal-safe flag).
  static const std::atomic<bool>& requested();
  // The signal that arrived last, or 0.
  static int signal_number();

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  struct sigaction old_hup_ {};
};

}  // namespace palp::cli

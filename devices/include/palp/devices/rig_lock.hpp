#pragma once
// The rig lock: one process drives a device at a time. Two processes commanding one stage
// interleave their moves (one's `G1` lands in the other's contact search), so whoever opens a
// serial or TCP device through the default opener first takes the device's rig lock and holds
// it for as long as the device is open, across reconnects; a second process is refused with
// kInUse naming the holder's pid and command. The in-process simulator (`sim`) needs none.
//
// A lock is a file in palpate's lock folder ($PALPATE_LOCK_DIR if set, else /run/lock/palpate,
// or /tmp/palpate-locks without /run/lock), named by the device: a serial device by its device
// number (every path to one port, symlinks and /dev/serial/by-id names included, meets one
// lock), a TCP device by the address its host resolves to and its port. The holder holds an
// flock(2) on it, which the kernel drops when the holder's descriptor closes, however the
// process ends (kill -9 included), and writes its pid, command and start time into it.

#include <cstdint>
#include <optional>
#include <string>

#include "palp/devices/device_error.hpp"

namespace palp::devices {

struct RigLockHolder {
  long pid = 0;         // 0 when the holder has not written its record yet
  std::string command;  // "palpate scan"
  std::string since;    // UTC ISO 8601
};

class RigLock {
 public:
  // Takes the lock `key` (serial_key, tcp_key) for device `device` ("stage") at `address`
  // (for messages). kInUse naming the holder when another process holds it, or another open
  // device of this one; kConnectFailed naming the lock file when it cannot be made or locked
  // (a symlink or other non-regular file at its name is refused).
  static Expected<RigLock> acquire(const std::string& key, const std::string& device,
                                   const std::string& address);
  // Who holds lock `key`, if anyone.
  static std::optional<RigLockHolder> holder(const std::string& key);

  // "serial-<major>-<minor>" of the character device `path` leads to (dev-inode for another
  // kind of file); nothing if it cannot be looked at (the open then reports why).
  static std::optional<std::string> serial_key(const std::string& path);
  // "tcp-<address>-<port>", the address being the first `host` resolves to (so "localhost"
  // and "127.0.0.1" meet), or `host` as given when it does not resolve.
  static std::string tcp_key(const std::string& host, std::uint16_t port);
  // The lock folder (see above), created if missing.
  static std::string directory();

  RigLock(RigLock&& other) noexcept;
  RigLock& operator=(RigLock&& other) noexcept;
  RigLock(const RigLock&) = delete;
  RigLock& operator=(const RigLock&) = delete;
  ~RigLock();  // releases the lock

 private:
  explicit RigLock(int fd) : fd_(fd) {}
  void release();
  int fd_ = -1;
};

}  // namespace palp::devices

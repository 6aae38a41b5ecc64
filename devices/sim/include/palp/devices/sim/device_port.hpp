#pragma once
// One simulated device as its connections see it: an emulator (GRBL, load-cell board, pulley)
// behind a mutex, with at most one host connected at a time (a serial port has one
// owner; a newer connection takes the port over and the older one reads as dropped).
// The TCP servers and the in-process transports both talk to a DevicePort, so the bytes
// a host sees are the same either way.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "palp/devices/sim/grbl_emulator.hpp"
#include "palp/devices/sim/load_cell_emulator.hpp"
#include "palp/devices/sim/pulley_emulator.hpp"

namespace palp::devices::sim {

class DevicePort {
 public:
  using Session = std::uint64_t;
  // What one call produced for the host.
  struct Io {
    std::string out;                     // bytes to deliver
    std::chrono::milliseconds delay{0};  // a slow-response fault: deliver after this (wall)
    bool drop = false;                   // close the connection after delivering `out`
  };

  virtual ~DevicePort() = default;
  const std::string& name() const { return name_; }

  // A host connects; `io` gets the greeting (banner / info line). Earlier sessions end.
  Session open(Io& io);
  void close(Session s);
  // Bytes from the host.
  Io write(Session s, std::string_view bytes);
  // Catch up with the clock (no input).
  Io poll(Session s);
  bool is_current(Session s) const;
  bool connected() const;
  // Simulated time at which poll() will have something to do (nullopt: nothing pending).
  std::optional<Duration> next_event() const;

 protected:
  explicit DevicePort(std::string name) : name_(std::move(name)) {}
  // Called with the mutex held.
  virtual void do_connect() = 0;
  virtual void do_disconnect() = 0;
  virtual void do_receive(std::string_view bytes) = 0;
  virtual void do_advance() = 0;
  virtual std::optional<Duration> do_next_event() const = 0;
  virtual std::string do_take_output() = 0;
  virtual bool do_take_disconnect_request() = 0;
  virtual std::chrono::milliseconds do_response_delay() const = 0;

  mutable std::mutex mutex_;

 private:
  Io collect();
  std::string name_;
  Session current_ = 0;
  Session next_id_ = 1;
};

// A DevicePort serving one emulator (GrblEmulator, LoadCellEmulator): the port's hooks
// forward to the emulator's functions of the same names.
template <typename Emulator>
class EmulatorPort final : public DevicePort {
 public:
  // `args` construct the emulator (e.g. world, unit, options).
  template <typename... Args>
  explicit EmulatorPort(std::string name, Args&&... args)
      : DevicePort(std::move(name)), emulator_(std::forward<Args>(args)...) {}
  // Runs f(emulator) under the port's lock (faults, introspection in tests).
  template <typename F>
  auto with_emulator(F&& f) {
    std::lock_guard lock(mutex_);
    return f(emulator_);
  }

 private:
  void do_connect() override { emulator_.connect(); }
  void do_disconnect() override { emulator_.disconnect(); }
  void do_receive(std::string_view bytes) override { emulator_.receive(bytes); }
  void do_advance() override { emulator_.advance(); }
  std::optional<Duration> do_next_event() const override { return emulator_.next_event(); }
  std::string do_take_output() override { return emulator_.take_output(); }
  bool do_take_disconnect_request() override { return emulator_.take_disconnect_request(); }
  std::chrono::milliseconds do_response_delay() const override { return emulator_.faults().response_delay; }

  Emulator emulator_;
};

using GrblPort = EmulatorPort<GrblEmulator>;
using LoadCellPort = EmulatorPort<LoadCellEmulator>;
using PulleyPort = EmulatorPort<PulleyEmulator>;

}  // namespace palp::devices::sim

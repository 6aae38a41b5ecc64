#pragma once
// The 3-channel load-cell board (HX711-style) as a host sees it: on connect it prints
// "# palpate-hx711x3 1.0 rate=80" and the current reading, then one line "a,b,c\r\n" of raw counts per sample
// period of simulated time, values from the World's load-cell model (sample k is the
// reading at time k * period). Bytes sent to the board are ignored.
//
// Driven like the GRBL emulator: the owner calls advance() whenever simulated time may
// have moved (an instant clock moves when a driver sleeps on it) and takes the output.
// When more readings are due than kMaxBacklog (a long jump of an instant clock, nobody
// reading), only the newest kMaxBacklog are produced: a serial line drops what nobody
// reads too. Not thread-safe: the owner serialises calls.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "palp/devices/sim/fault_injection.hpp"
#include "palp/devices/sim/world.hpp"

namespace palp::devices::sim {

class LoadCellEmulator {
 public:
  static constexpr std::int64_t kMaxBacklog = 256;

  explicit LoadCellEmulator(World& world);

  // A host opened the port: prints the info line and the current sample; then one
  // reading per elapsed period.
  void connect();
  void disconnect();
  void receive(std::string_view bytes);  // ignored, as by the board
  // Produces the readings whose sample time has been reached.
  void advance();
  // Simulated time of the next reading (nullopt while silenced by a fault).
  std::optional<Duration> next_event() const;

  bool has_output() const { return !out_.empty(); }
  std::string take_output();
  bool take_disconnect_request();

  const LoadCellFaults& faults() const { return faults_; }
  // Replaces the faults; stuck/saturated go to the World's load-cell model at once.
  void set_faults(LoadCellFaults faults);

  Duration period() const { return period_; }
  std::string info_line() const;

 private:
  std::int64_t index_of(Duration t) const { return t.count() / period_.count(); }

  World& world_;
  Duration period_;
  LoadCellFaults faults_;
  std::string out_;
  std::int64_t next_k_ = 0;
  std::size_t sent_ = 0;
  std::size_t sent_total_ = 0;
  bool connected_ = false;
  bool disconnect_request_ = false;
};

}  // namespace palp::devices::sim

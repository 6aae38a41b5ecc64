#pragma once
// The load-cell capability: the three cells that measure the secondary backbones'
// actuation forces tau_i, whatever board reads them out. grams = (counts - offset) * gain,
// per channel; tau_i in grams-force, compression/push positive (as the paper's tau,
// Eq. (13)/(15)). LoadCellBoard (load_cell_board.hpp) implements it for the streaming
// 3-channel board.
//
// Device failures come back as Expected/Status (device_error.hpp): kStale (the readings
// stopped or repeat), kSaturated (a channel at the end of its range), kProtocol, ...
//
// Threading: not thread-safe; one owner calls it.

#include <array>
#include <atomic>
#include <chrono>

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"

namespace palp::devices {

struct LoadCellCalibration {
  double offset_counts = 0.0;
  double gain_g_per_count = 1.0;
};

struct LoadCellAverage {
  int samples = 0;
  core::Vector3 mean_counts = core::Vector3::Zero();
  core::Vector3 mean_g = core::Vector3::Zero();  // calibrated
  core::Vector3 std_g = core::Vector3::Zero();   // sample standard deviation (n-1)
  core::Vector3 mean_n() const;                  // grams-force -> N
  core::Vector3 std_n() const;
};

// One reading of a stream, calibrated, with the rig clock's time (devices/clock.hpp).
struct StampedLoadCellReading {
  core::Vector3 tau_g = core::Vector3::Zero();
  std::chrono::nanoseconds arrived{0};  // when it was read
  std::chrono::nanoseconds acted{0};    // when the force it shows acted: arrived minus the latency
  core::Vector3 tau_n() const;          // grams-force -> N
};

class LoadCells {
 public:
  virtual ~LoadCells() = default;

  // Waits until the cells deliver a valid reading.
  virtual Status connect() = 0;
  // Mean and sample std of n readings taken after the call (none buffered before it).
  // Throws invalid_argument for n < 1 (n == 1 gives std 0).
  virtual Expected<LoadCellAverage> average(int n) = 0;
  // offset_i = mean counts of n fresh readings (gains unchanged).
  virtual Status tare(int n) = 0;
  virtual const std::array<LoadCellCalibration, 3>& calibration() const = 0;
  // Streaming, for work done while the robot slides: start_stream() drops what is buffered,
  // then each next_reading() returns the next reading as it arrives, stamped (kStale when
  // none comes).
  virtual Status start_stream() = 0;
  virtual Expected<StampedLoadCellReading> next_reading() = 0;
  // While *stop is true, average() and tare() end between two readings (and within a wait
  // for readings) with kInterrupted, nothing averaged. Null: never. Must outlive its
  // registration.
  virtual void set_stop_request(const std::atomic<bool>* stop) = 0;
};

}  // namespace palp::devices

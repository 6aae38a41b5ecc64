#pragma once
// A LoadCells test double: noise-free cells whose raw reading (counts, one count per
// gram-force) is whatever `tau_N` returns when read, e.g. a function of a fake stage's
// position. Calibration applies as on the real board: grams = (counts - offset) * gain.
// Failures can be scripted for the next average().

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <utility>

#include "palp/devices/load_cells.hpp"

namespace palp::devices {

class FakeLoadCells final : public LoadCells {
 public:
  using Source = std::function<core::Vector3()>;  // the true actuation forces tau (N) now

  explicit FakeLoadCells(Source tau_N) : tau_N_(std::move(tau_N)) {}

  Status connect() override;
  Expected<LoadCellAverage> average(int n) override;
  Status tare(int n) override;
  const std::array<LoadCellCalibration, 3>& calibration() const override { return calibration_; }
  // A stream of the source's value, one reading every 12.5 ms of its own count (no clock).
  Status start_stream() override { return ok(); }
  Expected<StampedLoadCellReading> next_reading() override;
  // A stop set before a call (or by the source while reading) ends it with kInterrupted.
  void set_stop_request(const std::atomic<bool>* stop) override { stop_ = stop; }

  void set_calibration(const std::array<LoadCellCalibration, 3>& c) { calibration_ = c; }
  // The next average() fails with `e` (once).
  void fail_next(DeviceError e) { fail_next_ = std::move(e); }
  // Readings averaged so far (sum of n over successful average() and tare() calls).
  int readings() const { return readings_; }

 private:
  core::Vector3 counts() const;

  Source tau_N_;
  std::array<LoadCellCalibration, 3> calibration_{};
  std::optional<DeviceError> fail_next_;
  int readings_ = 0;
  std::int64_t streamed_ = 0;
  const std::atomic<bool>* stop_ = nullptr;
};

}  // namespace palp::devices

#pragma once
// Driver for the 3-channel streaming load-cell board ("# palpate-hx711x3"), the LoadCells
// of this rig (load_cells.hpp). A negative gain flips a cell mounted the other way.
//
// Fresh readings: average() first drains stale buffered input, then waits
// clock.sleep_for(k * sample_period) and reads those k lines, in batches of up to 32, so an
// instant simulated clock makes the simulated board emit exactly the readings waited for.

#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "palp/core/types.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/load_cell_protocol.hpp"
#include "palp/devices/load_cells.hpp"
#include "palp/devices/transport.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::devices {

struct LoadCellOptions {
  std::string device = "loadcells";
  std::chrono::nanoseconds sample_period = std::chrono::microseconds(12500);  // 80 Hz
  // A reading arrives this long after the force it shows (the converter's filter, the link):
  // average() lets it pass before it counts readings, so none shows the time before the call.
  std::chrono::nanoseconds latency{0};
  // No complete reading within this (wall-clock transport wait) -> kStale.
  std::chrono::milliseconds read_timeout{500};
  // Raw counts at or beyond these are saturated (HX711: 24-bit two's complement).
  std::int32_t adc_min = -8388608;
  std::int32_t adc_max = 8388607;
  // This many identical consecutive raw readings (all three channels) -> kStale.
  int stale_repeat_limit = 50;
  // Lines that fail to parse in a row before kProtocol (single garbage lines are skipped).
  int max_invalid_lines = 20;
  std::array<LoadCellCalibration, 3> calibration{};
};

class LoadCellBoard final : public LoadCells {
 public:
  LoadCellBoard(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                LoadCellOptions options = {});

  // Waits for the first valid reading (skipping info lines; remembers the rate line).
  // kStale if nothing arrives within read_timeout.
  Status connect() override;
  // The next reading as it arrives (skips info/garbage lines). kStale (no line within
  // read_timeout, or a repeated reading beyond the limit), kSaturated (a channel at an ADC
  // limit; the error names the channel), kProtocol (only garbage).
  Expected<RawCounts> read_raw();
  // Waits out the latency, drains stale input, then N x (sleep_for(sample_period), read_raw()). Throws
  // invalid_argument for n < 1 (n == 1 gives std 0).
  Expected<LoadCellAverage> average(int n) override;
  // offset_i = mean counts of N fresh readings (gains unchanged).
  Status tare(int n) override;
  Status start_stream() override;
  // Polls without waiting on the transport and sleeps an eighth of a period on the clock
  // between polls; once a reading is overdue (the clock a period and a slice past the last
  // one), waits for it on the transport a little instead (kOverdueWait): kStale after
  // read_timeout (wall or rig time, at least 8 periods) without a reading, kInterrupted on a
  // stop request.
  Expected<StampedLoadCellReading> next_reading() override;
  void set_stop_request(const std::atomic<bool>* stop) override { stop_ = stop; }
  // With the channel tared and a known mass on it: gain = mass / (mean - offset). kProtocol
  // if the mean does not differ from the offset. Returns the new gain.
  Expected<double> calibrate_gain(int channel, double known_mass_g, int n);

  const std::array<LoadCellCalibration, 3>& calibration() const override { return options_.calibration; }
  void set_calibration(const std::array<LoadCellCalibration, 3>& c) { options_.calibration = c; }
  core::Vector3 to_grams(const RawCounts& counts) const;
  const std::string& info() const { return info_; }  // "# palpate-hx711x3 1.0 rate=80"
  std::optional<double> reported_rate_hz() const;
  const LoadCellOptions& options() const { return options_; }
  LineTransport& transport() { return *transport_; }

 private:
  DeviceError err(DeviceErrorKind kind, std::string message) const;
  // The next reading within `wall_timeout` (nullopt: none came), with the checks of read_raw.
  Expected<std::optional<RawCounts>> read_raw_within(std::chrono::nanoseconds wall_timeout);
  bool stop_requested() const { return stop_ && stop_->load(); }
  // Lets `d` pass on the clock, in slices while a stop request is registered; false if stopped.
  bool wait(std::chrono::nanoseconds d);

  std::unique_ptr<LineTransport> transport_;
  std::shared_ptr<Clock> clock_;
  LoadCellOptions options_;
  std::string info_;
  std::optional<RawCounts> last_raw_;
  int repeats_ = 0;
  // When the stream's last reading arrived (rig clock); empty before its first.
  std::optional<std::chrono::nanoseconds> last_arrival_;
  const std::atomic<bool>* stop_ = nullptr;
};

// As open_grbl_stage (grbl_stage.hpp), for device "loadcells".
Expected<std::unique_ptr<LoadCellBoard>> open_load_cell_board(
    std::string_view uri, LoadCellOptions options = {}, const std::shared_ptr<Clock>& clock = nullptr,
    const TransportOpener& opener = default_transport_opener());

}  // namespace palp::devices

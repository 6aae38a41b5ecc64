#include "palp/mapping/procedures/load_cell_calibration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "palp/mapping/rig/stoppable_wait.hpp"

namespace palp::procedures {
namespace {

devices::DeviceError interrupted() {
  return devices::make_error(devices::DeviceErrorKind::kInterrupted, "calibration",
                             "load-cell calibration stopped; nothing stored");
}

struct CountStats {
  double mean = 0.0;
  double std = 0.0;  // of one reading
};

// The mean and std of `n` readings of `channel` in counts, in chunks so that a stop is seen
// within a fraction of a second. The device reports grams by its current calibration;
// counts = grams / gain + offset, so the spread in counts is std_g / |gain|.
devices::Expected<CountStats> read_counts(devices::LoadCells& cells, int channel, int n,
                                          const std::atomic<bool>* stop) {
  const auto c = static_cast<std::size_t>(channel);
  const double gain = std::abs(cells.calibration()[c].gain_g_per_count);
  constexpr int kChunk = 20;
  double count = 0.0, mean = 0.0, m2 = 0.0;  // Chan et al.'s pairwise combination
  for (int done = 0; done < n;) {
    if (rig::detail::stop_requested(stop)) return interrupted();
    const int k = std::min(kChunk, n - done);
    auto avg = cells.average(k);
    if (!avg) return avg.error();
    const double chunk_mean = avg->mean_counts[channel];
    const double chunk_std = avg->std_g[channel] / gain;
    const double chunk_m2 = chunk_std * chunk_std * (k - 1);
    const double total = count + k;
    const double d = chunk_mean - mean;
    mean += d * k / total;
    m2 += chunk_m2 + d * d * count * k / total;
    count = total;
    done += k;
  }
  return CountStats{mean, count > 1 ? std::sqrt(m2 / (count - 1)) : 0.0};
}

}  // namespace

devices::Expected<LoadCellCalibrationResult> run_load_cell_calibration(
    devices::LoadCells& cells, devices::operator_io::CalibrationWeights& weights, devices::Clock& clock,
    const LoadCellCalibrationOptions& options) {
  if (!(std::isfinite(options.mass_g) && options.mass_g > 0.0)) {
    throw std::invalid_argument(fmt::format("calibration mass must be > 0 g, got {:g}", options.mass_g));
  }
  if (options.readings < 2) {
    throw std::invalid_argument(fmt::format("readings per level must be >= 2, got {}", options.readings));
  }
  LoadCellCalibrationResult result;
  result.mass_g = options.mass_g;
  result.readings = options.readings;
  for (int ch = 0; ch < 3; ++ch) {
    auto& out = result.channels[static_cast<std::size_t>(ch)];
    auto tare = read_counts(cells, ch, options.readings, options.stop);
    if (!tare) return tare.error();
    auto hung = weights.hang(ch, options.mass_g);
    if (!hung) {
      (void)weights.remove(ch);
      return hung.error();
    }
    devices::Expected<CountStats> loaded = interrupted();
    if (rig::detail::wait_unless_stopped(clock, options.settle_s,
                                         [&] { return rig::detail::stop_requested(options.stop); })) {
      loaded = read_counts(cells, ch, options.readings, options.stop);
    }
    auto removed = weights.remove(ch);
    if (!loaded) return loaded.error();
    if (!removed) return removed.error();
    const double change = loaded->mean - tare->mean;
    // A change the reading noise could explain is no measurement of a gain.
    const double n = options.readings;
    const double standard_error = std::sqrt((tare->std * tare->std + loaded->std * loaded->std) / n);
    if (std::abs(change) < std::max(2.0, 5.0 * standard_error)) {
      return devices::make_error(
          devices::DeviceErrorKind::kProtocol, "loadcells",
          fmt::format("channel {} changed by {:.2f} counts under {:g} g (noise {:.2f}): is the mass hung on "
                      "backbone {}?",
                      ch + 1, change, options.mass_g, standard_error, ch + 1));
    }
    out.offset_counts = tare->mean;
    out.loaded_counts = loaded->mean;
    out.gain_g_per_count = options.mass_g / change;
    out.noise_g = tare->std * std::abs(out.gain_g_per_count);
    if (!rig::detail::wait_unless_stopped(clock, options.settle_s,
                                          [&] { return rig::detail::stop_requested(options.stop); }))
      return interrupted();
  }
  return result;
}

}  // namespace palp::procedures

#include "palp/devices/load_cell_board.hpp"

#include <algorithm>

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace palp::devices {
namespace {

// A wait for readings is sliced this finely while a stop may come (a batch at 1 Hz lasts 32 s).
constexpr std::chrono::milliseconds kStopSlice{50};
// How long an overdue reading is waited for on the transport before the clock sleeps on: a
// simulated board behind a loopback socket answers within tens of microseconds.
constexpr std::chrono::milliseconds kOverdueWait{2};

}  // namespace

LoadCellBoard::LoadCellBoard(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                             LoadCellOptions options)
    : transport_(std::move(transport)), clock_(std::move(clock)), options_(std::move(options)) {
  if (!transport_) throw std::logic_error("LoadCellBoard: null transport");
  if (!clock_) clock_ = make_steady_clock();
  if (options_.adc_min >= options_.adc_max)
    throw std::invalid_argument("LoadCellBoard: adc_min must be below adc_max");
}

DeviceError LoadCellBoard::err(DeviceErrorKind kind, std::string message) const {
  return make_error(kind, options_.device, std::move(message));
}

bool LoadCellBoard::wait(std::chrono::nanoseconds d) {
  if (!stop_) {
    clock_->sleep_for(d);
    return true;
  }
  while (d > std::chrono::nanoseconds::zero()) {
    if (stop_requested()) return false;
    const auto slice = std::min<std::chrono::nanoseconds>(d, kStopSlice);
    clock_->sleep_for(slice);
    d -= slice;
  }
  return !stop_requested();
}

Status LoadCellBoard::connect() {
  last_raw_.reset();
  repeats_ = 0;
  // Let one sample period pass first, so that a board on an instant simulated clock has
  // a reading to send (a real board streams anyway).
  clock_->sleep_for(options_.sample_period);
  auto r = read_raw();
  if (!r) return r.error();
  return ok();
}

Expected<RawCounts> LoadCellBoard::read_raw() {
  auto r = read_raw_within(options_.read_timeout);
  if (!r) return r.error();
  if (!*r)
    return err(DeviceErrorKind::kStale,
               fmt::format("no reading within {} ms", options_.read_timeout.count()));
  return **r;
}

Expected<std::optional<RawCounts>> LoadCellBoard::read_raw_within(std::chrono::nanoseconds wall_timeout) {
  const auto deadline = std::chrono::steady_clock::now() + wall_timeout;
  int invalid = 0;
  while (true) {
    const auto left = std::max(
        std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - std::chrono::steady_clock::now()),
        std::chrono::nanoseconds::zero());
    auto got = transport_->read_line(left);
    if (!got) {
      if (got.error().kind == DeviceErrorKind::kTimeout) return std::optional<RawCounts>{};
      DeviceError e = got.error();
      e.device = options_.device;
      return e;
    }
    const LoadCellLine line = parse_load_cell_line(*got);
    if (line.kind == LoadCellLineKind::kInfo) {
      info_ = *got;
      continue;
    }
    if (line.kind == LoadCellLineKind::kInvalid) {
      // Single garbled lines happen on serial links; a board that only sends garbage is wrong.
      if (++invalid >= options_.max_invalid_lines)
        return err(DeviceErrorKind::kProtocol,
                   fmt::format("{} unparsable lines in a row, last '{}'", invalid, got->substr(0, 80)));
      continue;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      if (line.counts[i] <= options_.adc_min || line.counts[i] >= options_.adc_max)
        return err(DeviceErrorKind::kSaturated,
                   fmt::format("load cell {} at the ADC limit ({} counts, range {}..{})", i + 1,
                               line.counts[i], options_.adc_min, options_.adc_max));
    }
    if (last_raw_ && *last_raw_ == line.counts) {
      if (++repeats_ >= options_.stale_repeat_limit)
        return err(DeviceErrorKind::kStale,
                   fmt::format("identical reading {},{},{} repeated {} times (stuck board?)", line.counts[0],
                               line.counts[1], line.counts[2], repeats_ + 1));
    } else {
      repeats_ = 0;
    }
    last_raw_ = line.counts;
    return std::optional<RawCounts>{line.counts};
  }
}

Status LoadCellBoard::start_stream() {
  transport_->drain();
  last_arrival_.reset();
  return ok();
}

Expected<StampedLoadCellReading> LoadCellBoard::next_reading() {
  // Asking in slices of an eighth of a period stamps each reading within that of its arrival,
  // on a wall clock and on a simulated one alike (whose board emits a reading only once the
  // clock has passed its time).
  const auto slice =
      std::max<std::chrono::nanoseconds>(options_.sample_period / 8, std::chrono::microseconds(50));
  const auto silence_limit =
      std::max<std::chrono::nanoseconds>(options_.read_timeout, 8 * options_.sample_period);
  const auto wall_deadline = std::chrono::steady_clock::now() + options_.read_timeout;
  const auto rig_start = clock_->now();
  const auto due = last_arrival_.value_or(rig_start) + options_.sample_period + slice;
  while (true) {
    if (stop_requested()) return err(DeviceErrorKind::kInterrupted, "stopped while streaming readings");
    // Overdue: a board on a wall clock sends within its period, but a simulated one on an
    // instant clock behind a socket may still be sending while the host's sleeps run its clock
    // on; a short wait on the wall clock lets the reading arrive (stamped when it is due)
    // instead of the clock running hundreds of milliseconds past it.
    const bool overdue = clock_->now() >= due;
    auto r = read_raw_within(overdue ? kOverdueWait : std::chrono::nanoseconds::zero());
    if (!r) return r.error();
    if (*r) {
      StampedLoadCellReading s;
      s.tau_g = to_grams(**r);
      s.arrived = clock_->now();
      s.acted = s.arrived - options_.latency;
      last_arrival_ = s.arrived;
      return s;
    }
    if (clock_->now() - rig_start >= silence_limit || std::chrono::steady_clock::now() >= wall_deadline)
      return err(DeviceErrorKind::kStale,
                 fmt::format("no reading within {} ms", options_.read_timeout.count()));
    clock_->sleep_for(slice);
  }
}

core::Vector3 LoadCellBoard::to_grams(const RawCounts& counts) const {
  core::Vector3 g;
  for (int i = 0; i < 3; ++i) {
    const auto& c = options_.calibration[static_cast<std::size_t>(i)];
    g(i) = (static_cast<double>(counts[static_cast<std::size_t>(i)]) - c.offset_counts) * c.gain_g_per_count;
  }
  return g;
}

Expected<LoadCellAverage> LoadCellBoard::average(int n) {
  if (n < 1) throw std::invalid_argument(fmt::format("load-cell sample count {} must be at least 1", n));
  core::Vector3 mean = core::Vector3::Zero();
  core::Vector3 m2 = core::Vector3::Zero();
  // Wait for a batch of periods, then read the batch: the board streams on regardless, so
  // this is the same wait on a real board, and a simulated board on an instant clock
  // answers a whole batch at once instead of one hand-off per reading. Batches stay well
  // inside the simulated board's backlog.
  constexpr int kBatch = 32;
  const auto interrupted = [&](int k) {
    return err(DeviceErrorKind::kInterrupted, fmt::format("stopped after {} of {} readings", k - 1, n));
  };
  // Readings buffered before this call, or arriving within the latency after it, show the
  // force from before the call.
  if (options_.latency > std::chrono::nanoseconds::zero() && !wait(options_.latency)) return interrupted(1);
  transport_->drain();
  for (int k = 1; k <= n; ++k) {
    if (stop_requested()) return interrupted(k);
    if ((k - 1) % kBatch == 0 && !wait(options_.sample_period * std::min(kBatch, n - k + 1)))
      return interrupted(k);
    auto r = read_raw();
    if (!r) return r.error();
    const core::Vector3 x((*r)[0], (*r)[1], (*r)[2]);
    const core::Vector3 d = x - mean;  // Welford: stable for large offsets
    mean += d / k;
    m2 += d.cwiseProduct(x - mean);
  }
  LoadCellAverage a;
  a.samples = n;
  a.mean_counts = mean;
  const core::Vector3 std_counts = n > 1 ? core::Vector3((m2 / (n - 1)).cwiseSqrt()) : core::Vector3::Zero();
  for (int i = 0; i < 3; ++i) {
    const auto& c = options_.calibration[static_cast<std::size_t>(i)];
    a.mean_g(i) = (mean(i) - c.offset_counts) * c.gain_g_per_count;
    a.std_g(i) = std_counts(i) * std::abs(c.gain_g_per_count);
  }
  return a;
}

Status LoadCellBoard::tare(int n) {
  auto a = average(n);
  if (!a) return a.error();
  for (std::size_t i = 0; i < 3; ++i)
    options_.calibration[i].offset_counts = a->mean_counts(static_cast<int>(i));
  return ok();
}

Expected<double> LoadCellBoard::calibrate_gain(int channel, double known_mass_g, int n) {
  if (channel < 0 || channel > 2)
    throw std::invalid_argument(fmt::format("load-cell channel {} is not 0, 1 or 2", channel));
  if (!std::isfinite(known_mass_g) || known_mass_g == 0.0)
    throw std::invalid_argument(
        fmt::format("calibration mass {} g must be finite and non-zero", known_mass_g));
  auto a = average(n);
  if (!a) return a.error();
  auto& c = options_.calibration[static_cast<std::size_t>(channel)];
  const double delta = a->mean_counts(channel) - c.offset_counts;
  if (std::abs(delta) < 1.0)
    return err(
        DeviceErrorKind::kProtocol,
        fmt::format("load cell {} does not respond to the {} g mass (mean {:.1f} counts, offset {:.1f})",
                    channel + 1, known_mass_g, a->mean_counts(channel), c.offset_counts));
  c.gain_g_per_count = known_mass_g / delta;
  return c.gain_g_per_count;
}

std::optional<double> LoadCellBoard::reported_rate_hz() const { return parse_load_cell_rate_hz(info_); }

Expected<std::unique_ptr<LoadCellBoard>> open_load_cell_board(std::string_view uri, LoadCellOptions options,
                                                              const std::shared_ptr<Clock>& clock,
                                                              const TransportOpener& opener) {
  const DeviceUri parsed = parse_device_uri(uri);
  TransportOptions topts;
  topts.device = options.device;
  auto t = opener.open(parsed, topts);
  if (!t) return t.error();
  auto board =
      std::make_unique<LoadCellBoard>(std::move(*t), opener.clock_for(parsed, clock), std::move(options));
  if (auto c = board->connect(); !c) return c.error();
  return board;
}

}  // namespace palp::devices

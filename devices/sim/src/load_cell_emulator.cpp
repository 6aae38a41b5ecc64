#include "palp/devices/sim/load_cell_emulator.hpp"

#include <algorithm>
#include <cmath>

#include "palp/devices/load_cell_protocol.hpp"

namespace palp::devices::sim {

LoadCellEmulator::LoadCellEmulator(World& world) : world_(world), period_(world.load_cell_period()) {
  if (period_.count() <= 0) period_ = Duration{1};
}

std::string LoadCellEmulator::info_line() const {
  const double rate = world_.config().load_cells.rate_hz;
  std::string r = std::to_string(static_cast<long long>(std::llround(rate)));
  if (std::abs(rate - std::round(rate)) > 1e-9) {
    r = std::to_string(rate);
    r.erase(r.find_last_not_of('0') + 1);
  }
  return "# palpate-hx711x3 1.0 rate=" + r;
}

void LoadCellEmulator::connect() {
  out_.clear();
  out_ += info_line();
  out_ += "\r\n";
  // The board streams all the time: a host that opens the port gets a reading within a
  // period; here at once (the current sample), then one per elapsed period.
  next_k_ = index_of(world_.now());
  sent_ = 0;
  connected_ = true;
  disconnect_request_ = false;
  advance();
}

void LoadCellEmulator::disconnect() {
  connected_ = false;
  out_.clear();
}

void LoadCellEmulator::receive(std::string_view /*bytes*/) {}

void LoadCellEmulator::advance() {
  if (!connected_ || disconnect_request_) return;
  const std::int64_t k_now = index_of(world_.now());
  if (k_now < next_k_) return;
  next_k_ = std::max(next_k_, k_now - kMaxBacklog + 1);
  for (; next_k_ <= k_now; ++next_k_) {
    if (faults_.silent_after_lines != 0 && sent_ >= faults_.silent_after_lines) {
      next_k_ = k_now + 1;
      return;
    }
    const LoadCellReading r = world_.load_cell_sample(next_k_);
    ++sent_;
    ++sent_total_;
    if (faults_.garbage_every_lines != 0 && sent_total_ % faults_.garbage_every_lines == 0)
      out_ += faults_.garbage;
    out_ += format_load_cell_line(RawCounts{r.counts[0], r.counts[1], r.counts[2]});
    if (faults_.drop_after_lines != 0 && sent_ >= faults_.drop_after_lines) {
      faults_.drop_after_lines = 0;  // one-shot: a reconnect streams again
      disconnect_request_ = true;
      next_k_ = k_now + 1;
      return;
    }
  }
}

std::optional<Duration> LoadCellEmulator::next_event() const {
  if (!connected_ || disconnect_request_) return std::nullopt;
  if (faults_.silent_after_lines != 0 && sent_ >= faults_.silent_after_lines) return std::nullopt;
  return Duration{next_k_ * period_.count()};
}

std::string LoadCellEmulator::take_output() {
  std::string s;
  s.swap(out_);
  return s;
}

bool LoadCellEmulator::take_disconnect_request() {
  const bool r = disconnect_request_;
  disconnect_request_ = false;
  return r;
}

void LoadCellEmulator::set_faults(LoadCellFaults faults) {
  faults_ = std::move(faults);
  world_.clear_load_cell_faults();
  if (faults_.stuck) {
    for (int ch = 0; ch < 3; ++ch) world_.inject_load_cell_fault(ch, LoadCellFault::kStuck);
  }
  if (faults_.saturated_channel >= 1 && faults_.saturated_channel <= 3) {
    world_.inject_load_cell_fault(faults_.saturated_channel - 1, LoadCellFault::kSaturated);
  }
}

}  // namespace palp::devices::sim

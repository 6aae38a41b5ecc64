#include "fake_load_cells.hpp"

#include <stdexcept>

#include "palp/core/notation.hpp"

namespace palp::devices {

core::Vector3 FakeLoadCells::counts() const { return tau_N_() / core::kNewtonsPerGramForce; }

Status FakeLoadCells::connect() { return ok(); }

Expected<LoadCellAverage> FakeLoadCells::average(int n) {
  if (n < 1) throw std::invalid_argument("FakeLoadCells::average: n must be at least 1");
  if (auto e = std::exchange(fail_next_, std::nullopt)) return *e;
  const auto stopped = [&] { return stop_ && stop_->load(); };
  if (stopped()) return make_error(DeviceErrorKind::kInterrupted, "loadcells", "stopped before reading");
  const core::Vector3 mean_counts = counts();
  if (stopped()) return make_error(DeviceErrorKind::kInterrupted, "loadcells", "stopped while reading");
  readings_ += n;
  LoadCellAverage a;
  a.samples = n;
  a.mean_counts = mean_counts;
  for (int i = 0; i < 3; ++i)
    a.mean_g(i) = (a.mean_counts(i) - calibration_[i].offset_counts) * calibration_[i].gain_g_per_count;
  return a;
}

Expected<StampedLoadCellReading> FakeLoadCells::next_reading() {
  if (auto e = std::exchange(fail_next_, std::nullopt)) return *e;
  if (stop_ && stop_->load()) return make_error(DeviceErrorKind::kInterrupted, "loadcells", "stopped");
  StampedLoadCellReading r;
  const core::Vector3 c = counts();
  for (int i = 0; i < 3; ++i)
    r.tau_g(i) = (c(i) - calibration_[i].offset_counts) * calibration_[i].gain_g_per_count;
  r.arrived = std::chrono::microseconds(12500) * ++streamed_;
  r.acted = r.arrived;
  return r;
}

Status FakeLoadCells::tare(int n) {
  auto a = average(n);
  if (!a) return a.error();
  for (int i = 0; i < 3; ++i) calibration_[i].offset_counts = a->mean_counts(i);
  return ok();
}

}  // namespace palp::devices

#include "palp/mapping/scan/plan/probe_sequence.hpp"

namespace palp::scan {

FixedOrderSequence::FixedOrderSequence(std::vector<field::GridIndex> order) : order_(std::move(order)) {}

std::optional<field::GridIndex> FixedOrderSequence::next() {
  while (cursor_ < order_.size() && done_.count(order_[cursor_]) != 0) ++cursor_;
  if (cursor_ == order_.size()) return std::nullopt;
  return order_[cursor_];
}

void FixedOrderSequence::observe(const field::GridIndex& point, double /*stiffness_n_per_mm*/) {
  done_.insert(point);
}

bool FixedOrderSequence::starts_row(const field::GridIndex& point) const {
  // The session asks about the point next() just gave: answer from the cursor.
  if (cursor_ < order_.size() && order_[cursor_] == point) {
    return cursor_ == 0 || order_[cursor_ - 1].iy != point.iy;
  }
  for (std::size_t i = 0; i < order_.size(); ++i) {
    if (order_[i] == point) return i == 0 || order_[i - 1].iy != point.iy;
  }
  return false;
}

}  // namespace palp::scan

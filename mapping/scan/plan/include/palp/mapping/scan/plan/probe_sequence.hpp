#pragma once
// Which grid point to probe next. The scan session asks a ProbeSequence for points and
// tells it every result, so a raster (a fixed serpentine order) and an adaptive strategy
// (the next point chosen from what has been measured) share one probe loop, one storage
// path, one resume path and one safety behaviour.

#include <optional>
#include <set>
#include <vector>

#include "palp/mapping/field/grid_index.hpp"

namespace palp::scan {

class ProbeSequence {
 public:
  virtual ~ProbeSequence() = default;
  // The next point to probe; empty when the scan is done.
  virtual std::optional<field::GridIndex> next() = 0;
  // The result of probing `point` (NaN stiffness for a flagged point without a value).
  // Also called while resuming, in probe order, for every stored sample.
  virtual void observe(const field::GridIndex& point, double stiffness_n_per_mm) = 0;
  // How many points this sequence will probe in all (for progress); for an adaptive
  // strategy the probe budget.
  virtual int planned_points() const = 0;
  // True if `point` begins a new row of the plan (the "every_row" tare policy).
  virtual bool starts_row(const field::GridIndex& point) const = 0;
  // "raster" or "adaptive": stored with every sample.
  virtual const char* strategy_name() const = 0;
};

// A fixed order of grid points (the planner's serpentine raster); points already done
// (observed) are skipped, so a resumed scan continues where it stopped.
class FixedOrderSequence final : public ProbeSequence {
 public:
  explicit FixedOrderSequence(std::vector<field::GridIndex> order);
  std::optional<field::GridIndex> next() override;
  void observe(const field::GridIndex& point, double stiffness_n_per_mm) override;
  int planned_points() const override { return static_cast<int>(order_.size()); }
  bool starts_row(const field::GridIndex& point) const override;
  const char* strategy_name() const override { return "raster"; }

 private:
  std::vector<field::GridIndex> order_;
  std::set<field::GridIndex> done_;
  std::size_t cursor_ = 0;
};

}  // namespace palp::scan

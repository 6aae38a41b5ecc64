#include "point_strategy.hpp"

#include <cmath>

#include <fmt/format.h>

#include "palp/mapping/scan/maps/stiffness_surface.hpp"

namespace palp::scan::detail {

using storage::EventLevel;

std::pair<double, double> grid_point_mm(const RegionConfig& region, int ix, int iy) {
  return {region.origin_mm[0] + ix * region.step_mm, region.origin_mm[1] + iy * region.step_mm};
}

void PointStrategy::resume(SessionRun& run) {
  ProbeSequence& sequence = *run.start.sequence;
  // Every stored sample, in probe order, goes back into the sequence.
  const auto stored = run.repository.list_samples(run.scan_id);
  for (const auto& s : stored) sequence.observe({s.ix, s.iy}, s.stiffness_n_per_mm);
  // Their fitted contacts give the surface's slope to the probes that go on around them.
  stored_contacts_.clear();
  const bool sample_frame = run.config.calibration.sample_frame.has_value();
  for (const auto& s : stored) {
    if (s.flags != 0 || s.contact_method != "fit" || !std::isfinite(s.contact_z_mm)) continue;
    stored_contacts_.push_back(
        {sample_frame ? s.stage_x_mm : s.x_mm, sample_frame ? s.stage_y_mm : s.y_mm, s.contact_z_mm});
  }
  order_ = stored.empty() ? 0 : stored.back().probe_order + 1;
  done_ = static_cast<int>(stored.size());
  if (!stored.empty())
    run.log(EventLevel::kInfo, "resume", fmt::format("resuming with {} stored samples", done_));
  run.progress.done = done_;
  run.progress.planned = sequence.planned_points();
  run.progress.done_at_start = done_;
}

devices::Expected<StepEnd> PointStrategy::prepare(SessionRun& run) {
  cycle_ = std::make_unique<ProbeCycle>(run.config, run.rig, run.psi);
  cycle_->set_stop_request(&run.stop);
  cycle_->set_hold_stop(&run.hold_stop);
  for (const core::Vector3& c : stored_contacts_) cycle_->remember_contact(c(0), c(1), c(2));
  return StepEnd::kDone;
}

bool PointStrategy::next(SessionRun& run) {
  point_ = run.start.sequence->next();
  return point_.has_value();
}

devices::Expected<StepEnd> PointStrategy::run_unit(SessionRun& run) {
  const ScanConfig& config = run.config;
  ProbeSequence& sequence = *run.start.sequence;
  const field::GridIndex point = *point_;
  bool tare = false;
  switch (config.tare.policy) {
    case TarePolicy::kEveryPoint: tare = true; break;
    case TarePolicy::kEveryRow: tare = !tared_once_ || sequence.starts_row(point); break;
    case TarePolicy::kOnce: tare = !tared_once_; break;
    case TarePolicy::kNever: tare = false; break;
  }
  const auto [x_mm, y_mm] = grid_point_mm(config.region, point.ix, point.iy);
  auto outcome = cycle_->probe(point.ix, point.iy, x_mm, y_mm, tare);
  if (!outcome) return outcome.error();
  if (outcome->stopped) return StepEnd::kStopped;
  if (outcome->remeasured > 0) {
    run.log(EventLevel::kInfo, "hold",
            fmt::format("point ({}, {}) measured again: a feed hold came during its indentation or readings",
                        point.ix, point.iy));
  }
  if (tare) tared_once_ = true;
  storage::SampleRecord sample = outcome->sample;
  sample.scan_id = run.scan_id;
  sample.probe_order = order_++;
  sample.strategy = sequence.strategy_name();
  run.repository.insert_sample(sample, outcome->curve);  // with its curve, committed before the next probe
  ++done_;
  ++probed_;
  sequence.observe(point, sample.stiffness_n_per_mm);
  if (sample.flags != 0) {
    run.log(EventLevel::kWarning, "flagged",
            fmt::format("point ({}, {}) flags {:#x}", sample.ix, sample.iy, sample.flags));
  }
  ScanProgress& progress = run.progress;
  progress.done = done_;
  progress.last_stiffness_n_per_mm = sample.stiffness_n_per_mm;
  progress.ix = sample.ix;
  progress.iy = sample.iy;
  progress.x_mm = sample.x_mm;
  progress.y_mm = sample.y_mm;
  progress.normal_force_n = sample.normal_force_n;
  progress.flags = sample.flags;
  run.tell_progress();
  if (outcome->abort_scan) {
    run.log(EventLevel::kError, "safety",
            fmt::format("force above {} g at ({}, {}): scan aborted", config.probe.safety_force_limit_g,
                        sample.ix, sample.iy));
    return StepEnd::kSafetyAbort;
  }
  return StepEnd::kDone;
}

devices::Status PointStrategy::finish(SessionRun& /*run*/) { return devices::Done{}; }

void PointStrategy::conclude(SessionRun& run) {
  if (run.repository.count_samples(run.scan_id) == 0) return;
  const StiffnessSurface surface = store_surface_readings(run.repository, run.scan_id, run.config);
  run.log(EventLevel::kInfo, "surface", describe(surface));
}

devices::Status PointStrategy::retract(SessionRun& /*run*/, Why /*why*/) {
  if (!cycle_) return devices::Done{};  // nothing moved yet
  return cycle_->retract();
}

std::string PointStrategy::paused_message() const { return "paused by the operator; the tip is retracted"; }

std::string PointStrategy::retract_failed_message() const {
  return ": the retract failed; the tip may still be on the sample";
}

std::string PointStrategy::stopped_message(bool in_unit) const {
  return in_unit ? "stopped by the operator during a probe; the point is probed again on resume"
                 : "stopped by the operator";
}

std::string PointStrategy::held_in_unit_note() const {
  return "the point in progress is probed again on resume";
}

std::string PointStrategy::complete_message() const {
  return fmt::format("{} sample{}", done_, done_ == 1 ? "" : "s");
}

void PointStrategy::report(ScanResult& result) const {
  result.probed_this_run = probed_;
  result.total_samples = done_;
}

}  // namespace palp::scan::detail

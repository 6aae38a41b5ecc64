#pragma once
// Continuous (sliding): the procedure of continuous_scan.hpp as the session core's strategy. Its
// preparation is the surface registration and the baseline out of contact; its units are the
// lines, each stored with all its readings in one transaction as it ends.
//
// What is stored, and when (a kill -9 loses at most the contact search or the line in progress):
//   - each of the registration's lattice contacts as its search ends, committed before the
//     next search starts, and once the lattice is complete a "registration" event giving the
//     fit and its residual (and a warning for each point that found no contact, left out of
//     the fit);
//   - each line with all its readings in one transaction as the line ends (storage::LineRecord,
//     storage::ReadingRecord), flagged safety_limit when it tripped the force limit (the rest
//     of it skipped) and feed_hold when readings were taken during a hold (those are left out
//     of the map). A line the stop cut short is not stored: it is slid again on resume.
// Resuming searches only the lattice points without a stored contact (none when the lattice is
// complete), fits the surface once the lattice is, and slides only the lines not stored, along
// the same axis. Too few registration contacts to fit a surface end the run kNoSurface, the scan
// failed. ScanResult counts lines (probed_this_run: slid this run; total_samples: readings
// stored).

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "palp/devices/clock.hpp"
#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/scan/plan/continuous_plan.hpp"
#include "palp/mapping/scan/probe/sliding_segment.hpp"
#include "palp/mapping/scan/probe/surface_registration.hpp"
#include "palp/mapping/scan/session/continuous_scan.hpp"
#include "palp/mapping/scan/session/session_strategy.hpp"

namespace palp::scan::detail {

class LineStrategy final : public SessionStrategy {
 public:
  void resume(SessionRun& run) override;
  devices::Expected<StepEnd> prepare(SessionRun& run) override;
  bool next(SessionRun& run) override;
  devices::Expected<StepEnd> run_unit(SessionRun& run) override;
  devices::Status finish(SessionRun& run) override;
  devices::Status retract(SessionRun& run, Why why) override;

  std::string paused_message() const override;
  std::string retract_failed_message() const override;
  std::string stopped_message(bool in_unit) const override;
  std::string held_in_unit_note() const override;
  std::string complete_message() const override;
  void report(ScanResult& result) const override;

 private:
  // Raises the tip to `gap_mm` above the fitted surface where the stage stands (never lowers it).
  devices::Status rise_above_surface(SessionRun& run, double gap_mm);
  // Lifts the tip clear of the surface where the stage stands.
  devices::Status lift(SessionRun& run);
  // Lifts, then moves clear above (x, y).
  devices::Status clear_above(SessionRun& run, double x_mm, double y_mm);
  // Puts the tip down at a line's first waypoint from clear above it, taking a baseline there
  // first when the tip has touched since the last one.
  devices::Status put_down(SessionRun& run, const field::RowWaypoint& w);
  // From the baseline just clear of the last line's end to the next line's first waypoint.
  devices::Status hop_down(SessionRun& run, const field::RowWaypoint& w);
  // Over the waypoint kHoverGapMm above the fitted surface, then in onto it at the approach feed
  // (put_down and hop_down end so).
  devices::Status descend_onto(SessionRun& run, const field::RowWaypoint& w);
  // Lifts just clear of the surface at the line's end, takes a baseline and senses the line's
  // readings again with the baseline interpolated in time between its start's and this one.
  devices::Status hover_and_retare(SessionRun& run, ContinuousLine& line);
  // A baseline out of contact where the tip is (continuous.tare_readings averaged), for the
  // segments that follow.
  devices::Status take_tare(SessionRun& run);
  // Stores a line that ended (slid to its end, or cut by the force limit) with its readings.
  void store_line(SessionRun& run, const ContinuousLine& line);
  // The registration's event and warnings, once this run completed its lattice.
  void log_registration(SessionRun& run);

  ContinuousOptions options_;
  // What the scan stored before this run.
  std::vector<LatticeContact> stored_contacts_;
  std::optional<field::RowAxis> stored_axis_;
  std::set<int> done_lines_;
  long long lattice_points_ = 0;
  std::size_t contacts_stored_ = 0;
  std::int64_t readings_ = 0;

  devices::Clock::Duration started_{};
  std::optional<SurfaceRegistration> surface_;  // once registered
  field::RowAxis axis_ = field::RowAxis::kX;
  std::vector<PlannedLine> lines_;  // the lines left to slide, in order
  std::size_t next_line_ = 0;       // the one after the one next() picked
  std::unique_ptr<SlidingSegment> segment_;
  double travel_feed_ = 0.0;
  double slide_feed_ = 0.0;
  bool in_contact_ = false;
  // Just clear of the surface above the last line's end, where its closing baseline was taken.
  bool hovering_ = false;
  // The last baseline out of contact at psi: tau, and when it was read (rig clock, s); stale
  // once the tip has touched the sample since.
  core::Vector3 tare_tau_N_ = core::Vector3::Zero();
  double tare_time_s_ = 0.0;
  bool tare_stale_ = true;
  int previous_ = -2;  // the line slid last
  int slid_ = 0;       // lines stored this run
  double duration_s_ = 0.0;
  std::string failure_;
};

}  // namespace palp::scan::detail

// The continuous strategy's session on the in-process simulator: what it stores and when, the
// map made from the stored readings, and resuming after a stop or a device failure.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/mapping/compare/compare.hpp"
#include "palp/mapping/scan/maps/continuous_map.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "test_scan_session_support.hpp"
#include "wait_until.hpp"

namespace palp::scan {
namespace {

using ::testing::HasSubstr;
using testing::read_fixture;
using testing::ScanHarness;

std::string continuous_one_ball() {
  return testing::edit(read_fixture("test_one_ball.toml"), "strategy = \"raster\"",
                       "strategy = \"continuous\"");
}

bool has_event(storage::Repository& repo, std::int64_t scan_id, const std::string& kind,
               storage::EventLevel level) {
  const auto events = repo.list_events(scan_id);
  return std::any_of(events.begin(), events.end(),
                     [&](const auto& e) { return e.kind == kind && e.level == level; });
}

TEST(ContinuousSession, StoresTheRegistrationAndEveryLineWithItsReadings) {
  ScanHarness h(continuous_one_ball());
  const std::atomic<bool> never{false};
  std::vector<ScanProgress> told;
  const ScanResult r = h.run_continuous(never, [&](const ScanProgress& p) { told.push_back(p); });
  ASSERT_EQ(r.end, ScanEnd::kComplete) << (r.error ? r.error->describe() : "");
  EXPECT_EQ(h.status(), storage::ScanStatus::kComplete);

  const auto contacts = h.repo().list_surface_contacts(h.scan_id());
  EXPECT_GE(contacts.size(), 4u);
  for (const auto& c : contacts)
    EXPECT_TRUE(std::isfinite(c.contact_z_mm)) << "the block is under every point";
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "registration", storage::EventLevel::kInfo));

  // Lines along y (across the bending plane), one per grid column, serpentine.
  const auto lines = h.repo().list_lines(h.scan_id());
  ASSERT_EQ(static_cast<int>(lines.size()), h.config().region.nx());
  std::int64_t readings = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i].line_index, static_cast<int>(i));
    EXPECT_EQ(lines[i].axis, "y");
    EXPECT_EQ(lines[i].flags, 0u);
    EXPECT_GT(lines[i].reading_count, 20) << "6 mm at 30 mm/s and 80 Hz";
    EXPECT_LT(lines[i].started_s, lines[i].finished_s);
    readings += lines[i].reading_count;
  }
  EXPECT_EQ(r.total_samples, readings);
  EXPECT_EQ(r.probed_this_run, static_cast<int>(lines.size()));
  EXPECT_TRUE(h.samples().empty()) << "a continuous scan stores readings, not probes";

  // Every reading lies on its line (x of the column), inside the region, pressing on the tip.
  const auto stored = h.repo().list_readings(h.scan_id());
  ASSERT_EQ(static_cast<std::int64_t>(stored.size()), readings);
  const RegionConfig& region = h.config().region;
  for (const auto& rd : stored) {
    EXPECT_NEAR(rd.x_mm, region.origin_mm[0] + rd.line_index * region.step_mm, 0.05);
    EXPECT_GE(rd.y_mm, region.origin_mm[1] - 0.1);
    EXPECT_LE(rd.y_mm, region.origin_mm[1] + region.size_mm[1] + 0.1);
    EXPECT_GT(rd.normal_force_n, 0.0);
    EXPECT_EQ(rd.flags, 0u);
  }
  // Progress counts lines, the last report all of them.
  ASSERT_FALSE(told.empty());
  EXPECT_TRUE(told.back().counts_lines);
  EXPECT_EQ(told.back().done, region.nx());
  EXPECT_EQ(told.back().planned, region.nx());
  EXPECT_EQ(told.back().readings, readings);
  EXPECT_FALSE(h.world().contact().contact.in_contact) << "lifted clear at the end";
}

TEST(ContinuousSession, TheStoredMapFindsTheBallsAndEstimatesTheFriction) {
  ScanHarness h(testing::edit(read_fixture("paper_phantom.toml"), "strategy = \"raster\"",
                              "strategy = \"continuous\""));
  const std::atomic<bool> never{false};
  ASSERT_EQ(h.run_continuous(never).end, ScanEnd::kComplete);
  testing::TempFolder out;
  MapRequest request;
  request.scan_id = h.scan_id();
  request.image = out.path() / "continuous.png";
  const MapReport report = make_scan_map(h.repo(), request);
  const auto balls = h.world().inclusion_stage_xy_mm();
  const compare::PeakScore score =
      compare::score_peaks(report.peaks, balls, {.found_within_mm = 0.5, .false_beyond_mm = 3.0});
  EXPECT_EQ(score.found, static_cast<int>(balls.size()));
  EXPECT_EQ(score.false_peaks, 0);
  // The stored peaks are the report's.
  const auto stored_peaks = h.repo().list_peaks(report.map_id);
  ASSERT_EQ(stored_peaks.size(), report.peaks.size());
  EXPECT_TRUE(std::filesystem::exists(report.image));
  ASSERT_FALSE(report.friction_ratio_image.empty());
  EXPECT_TRUE(std::filesystem::exists(report.friction_ratio_image));
  const auto maps = h.repo().list_maps(h.scan_id());
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_EQ(maps[0].kind, "stiffness");
  EXPECT_EQ(maps[1].kind, "friction_ratio");
  EXPECT_EQ(maps[2].kind, "modulus") << "E from each bin's force at the known depth";
  EXPECT_TRUE(h.repo().list_peaks(maps[1].id).empty()) << "a friction map has no peaks";

  // The friction ratio estimates the simulated phantom's mu (0.3) everywhere on the grid.
  const StoredContinuous stored = load_continuous(h.repo(), h.scan_id());
  const ContinuousBins bins = bin_stored(h.config(), stored);
  const auto ratios = bins.friction_ratio.records();
  ASSERT_EQ(ratios.size(), bins.friction_ratio.geometry().size());
  double mean = 0.0;
  for (const auto& g : ratios) mean += g.stiffness_n_per_mm / static_cast<double>(ratios.size());
  EXPECT_NEAR(mean, h.world().config().phantom.friction_coefficient, 0.05);
  // The bins' CSV: a header and a row per grid point.
  const auto bins_csv = std::find_if(report.data_files.begin(), report.data_files.end(), [](const auto& p) {
    return p.filename().string().ends_with("_bins.csv");
  });
  ASSERT_NE(bins_csv, report.data_files.end());
  std::ifstream csv(*bins_csv);
  const auto rows = std::count(std::istreambuf_iterator<char>(csv), std::istreambuf_iterator<char>(), '\n');
  EXPECT_EQ(rows, 1 + static_cast<long>(bins.stiffness.geometry().size()));
}

TEST(ContinuousSession, AStopBetweenLinesInterruptsAndResumeSlidesOnlyTheRest) {
  ScanHarness h(continuous_one_ball());
  std::atomic<bool> stop{false};
  const ScanResult first = h.run_continuous(stop, [&](const ScanProgress& p) {
    if (p.done == 2) stop.store(true);
  });
  EXPECT_EQ(first.end, ScanEnd::kInterrupted);
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "stop", storage::EventLevel::kWarning));
  const auto before = h.repo().list_lines(h.scan_id());
  ASSERT_EQ(before.size(), 2u);
  const auto contacts = h.repo().list_surface_contacts(h.scan_id());
  EXPECT_FALSE(h.world().contact().contact.in_contact) << "lifted clear after the stop";

  h.open();  // a new process: a fresh simulator and rig
  const std::atomic<bool> never{false};
  const ScanResult second = h.run_continuous(never);
  ASSERT_EQ(second.end, ScanEnd::kComplete) << (second.error ? second.error->describe() : "");
  EXPECT_EQ(second.probed_this_run, h.config().region.nx() - 2);
  const auto after = h.repo().list_lines(h.scan_id());
  ASSERT_EQ(static_cast<int>(after.size()), h.config().region.nx());
  std::set<int> indices;
  for (const auto& l : after) indices.insert(l.line_index);
  EXPECT_EQ(static_cast<int>(indices.size()), h.config().region.nx()) << "no line twice";
  EXPECT_EQ(after[0].id, before[0].id);
  EXPECT_EQ(after[1].id, before[1].id);
  EXPECT_EQ(h.repo().list_surface_contacts(h.scan_id()).size(), contacts.size())
      << "the registration is not run again";
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "resume", storage::EventLevel::kInfo));
}

TEST(ContinuousSession, AStopDuringTheRegistrationStoresNothingAndResumeRegistersAgain) {
  ScanHarness h(continuous_one_ball());
  const std::atomic<bool> stop{true};
  const ScanResult first = h.run_continuous(stop);
  EXPECT_EQ(first.end, ScanEnd::kInterrupted);
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  EXPECT_TRUE(h.repo().list_surface_contacts(h.scan_id()).empty());
  EXPECT_TRUE(h.repo().list_lines(h.scan_id()).empty());
  const auto events = h.repo().list_events(h.scan_id());
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const auto& e) {
    return e.kind == "stop" && e.message.find("during the registration") != std::string::npos;
  }));
  EXPECT_FALSE(h.world().contact().contact.in_contact);

  h.open();
  const std::atomic<bool> never{false};
  ASSERT_EQ(h.run_continuous(never).end, ScanEnd::kComplete);
  EXPECT_FALSE(h.repo().list_surface_contacts(h.scan_id()).empty());
  EXPECT_EQ(static_cast<int>(h.repo().list_lines(h.scan_id()).size()), h.config().region.nx());
}

TEST(ContinuousSession, ALoadCellFailureMidLineLosesThatLineOnlyAndResumeRedoesIt) {
  ScanHarness h(continuous_one_ball());
  // Once the first line is stored, the board's connection drops at its next reading: in the
  // second line's stream.
  const std::atomic<bool> never{false};
  const ScanResult first = h.run_continuous(never, [&](const ScanProgress& p) {
    if (p.done != 1) return;
    devices::sim::LoadCellFaults drop;
    drop.drop_after_lines = 1;
    h.sim().set_load_cell_faults(drop);
  });
  ASSERT_EQ(first.end, ScanEnd::kDeviceFailure);
  ASSERT_TRUE(first.error.has_value());
  EXPECT_EQ(first.error->device, "loadcells") << first.error->describe();
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "device", storage::EventLevel::kError));
  const auto before = h.repo().list_lines(h.scan_id());
  ASSERT_LT(static_cast<int>(before.size()), h.config().region.nx());
  ASSERT_EQ(before.size(), 1u) << "the fault came in the second line";
  std::int64_t stored_readings = 0;
  for (const auto& l : before) stored_readings += l.reading_count;
  EXPECT_EQ(h.repo().count_readings(h.scan_id()), stored_readings) << "nothing of the cut line is stored";
  EXPECT_FALSE(h.world().contact().contact.in_contact) << "the stage still answers: lifted clear";

  h.open();
  const ScanResult second = h.run_continuous(never);
  ASSERT_EQ(second.end, ScanEnd::kComplete) << (second.error ? second.error->describe() : "");
  EXPECT_EQ(second.probed_this_run, h.config().region.nx() - static_cast<int>(before.size()));
  EXPECT_EQ(static_cast<int>(h.repo().list_lines(h.scan_id()).size()), h.config().region.nx());
}

TEST(ContinuousSession, TheForceLimitFlagsTheLineAndAbortsByPolicy) {
  // Over the ball the lines' readings reach 37 to 42 g (two draws of the registration), the
  // background's 5 to 12 g: a 25 g limit trips on the lines over the ball only.
  const std::string limited =
      testing::edit(continuous_one_ball(), "safety_force_limit_g = 400", "safety_force_limit_g = 25");
  {
    ScanHarness h(limited);
    const std::atomic<bool> never{false};
    const ScanResult r = h.run_continuous(never);
    ASSERT_EQ(r.end, ScanEnd::kComplete);
    const auto lines = h.repo().list_lines(h.scan_id());
    ASSERT_EQ(static_cast<int>(lines.size()), h.config().region.nx()) << "skip: every line stored";
    const auto tripped = std::count_if(lines.begin(), lines.end(), [](const auto& l) {
      return (l.flags & storage::sample_flags::kSafetyLimit) != 0;
    });
    EXPECT_GE(tripped, 1);
    EXPECT_LT(tripped, static_cast<long>(lines.size()));
    EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "safety", storage::EventLevel::kWarning));
  }
  {
    ScanHarness h(testing::edit(limited, "on_safety_limit = \"skip\"", "on_safety_limit = \"abort\""));
    const std::atomic<bool> never{false};
    const ScanResult r = h.run_continuous(never);
    EXPECT_EQ(r.end, ScanEnd::kSafetyAbort);
    EXPECT_EQ(h.status(), storage::ScanStatus::kFailed);
    const auto lines = h.repo().list_lines(h.scan_id());
    ASSERT_FALSE(lines.empty());
    EXPECT_NE(lines.back().flags & storage::sample_flags::kSafetyLimit, 0u) << "the tripped line is stored";
    EXPECT_FALSE(h.world().contact().contact.in_contact);
  }
}

// The operator presses feed hold `delay` after the `nth` move at the sliding feed (F2280: 38 mm/s;
// the 1st slides line 0, the 2nd steps over to line 1, the 3rd slides line 1) arrives,
// and cycle start `release` later.
devices::sim::GrblFaults hold_while_sliding(std::size_t nth, std::chrono::milliseconds delay,
                                            std::chrono::milliseconds release) {
  devices::sim::GrblFaults f;
  f.hold_match = devices::sim::LinePattern("G1.*F2280");
  f.hold_count = nth;
  f.hold_delay = delay;
  f.hold_release = release;
  return f;
}

TEST(ContinuousSession, AFeedHoldWhileSlidingFlagsItsReadingsAndLeavesThemOutOfTheMap) {
  using namespace std::chrono_literals;
  ScanHarness h(continuous_one_ball());
  h.sim().set_faults(devices::sim::kStage, hold_while_sliding(3, 100ms, 1000ms));
  const std::atomic<bool> never{false};
  bool told_paused = false;
  const ScanResult r = h.run_continuous(never, [&](const ScanProgress& p) { told_paused |= p.paused; });
  ASSERT_EQ(r.end, ScanEnd::kComplete) << (r.error ? r.error->describe() : "");
  EXPECT_TRUE(told_paused);
  const auto lines = h.repo().list_lines(h.scan_id());
  ASSERT_EQ(static_cast<int>(lines.size()), h.config().region.nx()) << "a hold ends no line";
  const auto held_lines = std::count_if(lines.begin(), lines.end(), [](const auto& l) {
    return (l.flags & storage::sample_flags::kFeedHold) != 0;
  });
  EXPECT_EQ(held_lines, 1);
  const auto readings = h.repo().list_readings(h.scan_id());
  const auto held = std::count_if(readings.begin(), readings.end(), [](const auto& rd) {
    return (rd.flags & storage::sample_flags::kFeedHold) != 0;
  });
  EXPECT_GT(held, 40) << "about a second at 80 Hz stood in the hold";
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "hold", storage::EventLevel::kInfo));
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "flagged", storage::EventLevel::kWarning));

  // The map's bins hold every unflagged reading on the grid and none of the held ones.
  const StoredContinuous stored = load_continuous(h.repo(), h.scan_id());
  const ContinuousBins with_hold = bin_stored(h.config(), stored);
  StoredContinuous unflagged = stored;
  std::erase_if(unflagged.readings, [](const auto& rd) { return rd.flags != 0; });
  const ContinuousBins without = bin_stored(h.config(), unflagged);
  const field::FieldGeometry& g = with_hold.stiffness.geometry();
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      EXPECT_EQ(with_hold.stiffness.count(ix, iy), without.stiffness.count(ix, iy));
      EXPECT_GT(with_hold.stiffness.count(ix, iy), 0)
          << "the hold's line still covers its points: (" << ix << ", " << iy << ")";
    }
  }
}

TEST(ContinuousSession, AHoldLongerThanMaxHoldEndsTheScanInterruptedAndTheLineIsSlidAgain) {
  using namespace std::chrono_literals;
  ScanHarness h(testing::edit(continuous_one_ball(), "[scan]\n", "[scan]\nmax_hold_s = 0.5\n"));
  h.sim().set_faults(devices::sim::kStage, hold_while_sliding(3, 100ms, 2000ms));
  const std::atomic<bool> never{false};
  const ScanResult first = h.run_continuous(never);
  EXPECT_EQ(first.end, ScanEnd::kInterrupted);
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "hold", storage::EventLevel::kWarning));
  const auto before = h.repo().list_lines(h.scan_id());
  EXPECT_LT(static_cast<int>(before.size()), h.config().region.nx());
  for (const auto& l : before) EXPECT_EQ(l.flags, 0u) << "the held line is not stored";
  EXPECT_FALSE(h.world().contact().contact.in_contact);

  h.open();
  const ScanResult second = h.run_continuous(never);
  ASSERT_EQ(second.end, ScanEnd::kComplete);
  EXPECT_EQ(static_cast<int>(h.repo().list_lines(h.scan_id()).size()), h.config().region.nx());
}

TEST(ContinuousSession, AnOperatorsPauseHoldsLiftedClearBetweenLinesUntilResumed) {
  ScanHarness h(continuous_one_ball());
  std::atomic<bool> stop{false};
  std::atomic<bool> pause{false};
  ScanHarness::Controls controls;
  controls.pause = &pause;
  std::vector<std::string> heard;  // on the session's thread
  std::atomic<bool> holding{false};
  controls.on_event = [&](storage::EventLevel, const std::string& kind, const std::string&) {
    heard.push_back(kind);
    if (kind == "pause") holding.store(true);
  };
  bool in_contact_while_paused = true;
  std::size_t lines_while_paused = 0;
  std::thread operator_thread;
  controls.on_progress = [&](const ScanProgress& p) {
    if (p.done != 2 || operator_thread.joinable()) return;
    pause.store(true);
    operator_thread = std::thread([&] {
      EXPECT_TRUE(::palp::testing::wait_until([&] { return holding.load(); })) << "the session never held";
      // However often it is looked at while held: the tip out, no line slid.
      in_contact_while_paused = false;
      for (int look = 0; look < 20; ++look) {
        in_contact_while_paused = in_contact_while_paused || h.world().contact().contact.in_contact;
        lines_while_paused = std::max(lines_while_paused, h.repo().list_lines(h.scan_id()).size());
      }
      pause.store(false);
    });
  };
  const ScanResult r = h.run(stop, controls);
  operator_thread.join();
  EXPECT_FALSE(in_contact_while_paused) << "the tip stays in the sample while paused";
  EXPECT_EQ(lines_while_paused, 2u) << "slid while paused";
  EXPECT_EQ(r.end, ScanEnd::kComplete);
  EXPECT_EQ(static_cast<int>(h.repo().list_lines(h.scan_id()).size()), h.config().region.nx());
  const auto pause_at = std::find(heard.begin(), heard.end(), "pause");
  ASSERT_NE(pause_at, heard.end());
  EXPECT_NE(std::find(pause_at, heard.end(), "resume"), heard.end());
  EXPECT_EQ(heard.back(), "complete");
}

TEST(ContinuousSession, NoSurfaceToRegisterMarksTheScanFailed) {
  // The region's safe Z far above a search range that cannot reach the block.
  ScanHarness h(testing::edit(continuous_one_ball(), "search_range_mm = 15", "search_range_mm = 0.5"));
  const std::atomic<bool> never{false};
  const ScanResult r = h.run_continuous(never);
  EXPECT_EQ(r.end, ScanEnd::kNoSurface);
  EXPECT_THAT(r.failure, HasSubstr("the surface fit needs at least 3"));
  EXPECT_EQ(h.status(), storage::ScanStatus::kFailed);
  EXPECT_TRUE(has_event(h.repo(), h.scan_id(), "registration", storage::EventLevel::kError));
}

}  // namespace
}  // namespace palp::scan

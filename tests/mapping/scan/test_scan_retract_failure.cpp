// A stage that fails while the tip is in the sample cannot retract it either: the session says
// so (ScanResult::retract_error, a "retract" warning event), and only then.

#include <algorithm>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using ::testing::HasSubstr;
using testing::read_fixture;
using testing::ScanHarness;

// The stage's connection drops after `lines` lines of the one-ball scan.
ScanResult run_dropping_after(ScanHarness& h, int lines) {
  devices::sim::GrblFaults drop;
  drop.drop_after_lines = lines;
  h.sim().set_faults(devices::sim::kStage, drop);
  return h.run();
}

TEST(ScanRetractFailure, ADropInContactSaysTheTipMayStillBeOnTheSample) {
  // The threshold method, whose indentation the count of lines below is placed in.
  ScanHarness h(testing::edit(read_fixture("test_one_ball.toml"), "contact_threshold_g = 3",
                              "contact_threshold_g = 3\nmethod = \"threshold\""));
  // 150 lines: the drop comes during the second point's contact search, past contact.
  const ScanResult r = run_dropping_after(h, 150);
  ASSERT_EQ(r.end, ScanEnd::kDeviceFailure);
  ASSERT_TRUE(h.world().contact().contact.in_contact) << "the premise: the tip is in the sample";
  ASSERT_TRUE(r.retract_error.has_value());
  EXPECT_EQ(r.retract_error->device, "stage");
  const auto events = h.repo().list_events(h.scan_id());
  const auto retract =
      std::find_if(events.begin(), events.end(), [](const auto& e) { return e.kind == "retract"; });
  ASSERT_NE(retract, events.end());
  EXPECT_THAT(retract->message, HasSubstr("the tip may still be on the sample"));
}

TEST(ScanRetractFailure, ADropAboveTheSampleSaysNothingOfTheTip) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  // 151 lines: the drop comes while the stage travels at the clearance height (after the first
  // point's search in steps of probe.depth_mm).
  const ScanResult r = run_dropping_after(h, 151);
  ASSERT_EQ(r.end, ScanEnd::kDeviceFailure);
  ASSERT_FALSE(h.world().contact().contact.in_contact);
  EXPECT_FALSE(r.retract_error.has_value());
}

}  // namespace
}  // namespace palp::scan

// The curve method's refusals on the simulator: a stroke halted at the safety limit, a stroke
// during which a load cell reaches its ADC limit, a curve that never rises and a curve too
// noisy to fit each get their own flag, keep their readings for inspection and never a fitted
// contact, stiffness or modulus.

#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::read_fixture;
using testing::ScanHarness;
namespace flags = storage::sample_flags;

// The one-ball strip with the curve method; the ball is under stage (75, 22.5).
std::string curve_text() {
  return edit(read_fixture("test_one_ball.toml"), "contact_threshold_g = 3",
              "contact_threshold_g = 3\nmethod = \"curve\"");
}

struct CurveCycle {
  ScanHarness h;
  ProbeCycle cycle;
  explicit CurveCycle(const std::string& text) : h(text), cycle(h.config(), h.rig(), h.psi()) {
    auto set = h.rig().robot.set_configuration(h.psi());
    if (!set) throw std::runtime_error(set.error().describe());
  }
  ProbeOutcome probe(int ix, double x, double y) {
    auto out = cycle.probe(ix, 0, x, y, ix == 0);
    if (!out) throw std::runtime_error(out.error().describe());
    return *out;
  }
};

// What every refused curve shares: its flag alone, the readings kept, no number from them.
void expect_refused(const ProbeOutcome& o, std::uint32_t flag) {
  EXPECT_EQ(o.sample.flags, flag);
  EXPECT_EQ(o.sample.contact_method, "fit");
  EXPECT_TRUE(std::isnan(o.sample.stiffness_n_per_mm));
  EXPECT_TRUE(std::isnan(o.sample.modulus_kpa));
}

// Over the ball the stroke's force passes 40 g before the depth (about 66 g at 0.5 mm).
TEST(ProbeCurveRefusals, AStrokeHaltedAtTheSafetyLimitIsFlaggedSafetyLimitAndRetracted) {
  CurveCycle c(edit(curve_text(), "safety_force_limit_g = 400", "safety_force_limit_g = 40"));
  const ProbeOutcome o = c.probe(0, 75.0, 22.5);
  expect_refused(o, flags::kSafetyLimit);
  ASSERT_FALSE(o.curve.empty()) << "the readings up to the halt are kept";
  double peak_n = 0.0;
  for (const auto& r : o.curve) peak_n = std::max(peak_n, r.normal_force_n);
  EXPECT_GT(core::newtons_to_grams(peak_n), 30.0) << "halted near the limit, not before";
  EXPECT_FALSE(c.h.world().contact().contact.in_contact) << "retracted";
  // The next point, on the background, is measured.
  const ProbeOutcome next = c.probe(1, 81.0, 22.5);
  EXPECT_EQ(next.sample.flags, 0u);
  EXPECT_TRUE(std::isfinite(next.sample.modulus_kpa));
}

// Backbone 1 rests at about -630 g and falls to about -1,180 g over the stroke into the ball
// (the crossing at about -640 g): with its zero 1,148 counts down, the 12-bit ADC's -2,048
// limit is met at about -900 g, halfway down the stroke and well past the threshold search.
TEST(ProbeCurveRefusals, AStrokeDuringWhichALoadCellSaturatesIsFlaggedSaturated) {
  CurveCycle c(edit(curve_text(), "[simulator.noise]",
                    "[simulator.load_cells]\noffset_counts = [-1148, 0, 0]\n\n[simulator.noise]"));
  const ProbeOutcome o = c.probe(0, 75.0, 22.5);
  expect_refused(o, flags::kSaturated);
  EXPECT_FALSE(o.curve.empty()) << "the readings up to the saturation are kept";
  EXPECT_FALSE(c.h.world().contact().contact.in_contact) << "retracted";
}

// x = 99 lies beyond the strip's end: the stroke predicted from the last contact meets
// nothing, and neither does the search that follows it.
TEST(ProbeCurveRefusals, ACurveThatNeverRisesIsFlaggedNoContact) {
  CurveCycle c(curve_text());
  const ProbeOutcome on = c.probe(0, 81.0, 22.5);
  ASSERT_EQ(on.sample.flags, 0u);
  const ProbeOutcome off = c.probe(1, 99.0, 22.5);
  EXPECT_EQ(off.sample.flags, flags::kNoContact);
  EXPECT_TRUE(std::isnan(off.sample.stiffness_n_per_mm));
  EXPECT_TRUE(std::isnan(off.sample.modulus_kpa));
}

// A 0.1 mm indentation on twice the paper's noise: the curve cannot place its contact within a
// fifth of the depth (0.02 mm; it scatters about 0.04 mm here).
TEST(ProbeCurveRefusals, ACurveTooNoisyToFitIsFlaggedTooNoisyWithItsFitStated) {
  std::string text = edit(curve_text(), "load_cell_g = 10", "load_cell_g = 20");
  text = edit(text, "depth_mm = 0.5\nsettle_s", "depth_mm = 0.1\nsettle_s");  // the probe's, not the ball's
  CurveCycle c(text);
  int too_noisy = 0;
  for (int i = 0; i < 4; ++i) {
    const ProbeOutcome o = c.probe(i, 81.0, 18.5 + 2.0 * i);
    if (o.sample.flags != flags::kTooNoisy) continue;
    ++too_noisy;
    expect_refused(o, flags::kTooNoisy);
    EXPECT_GT(o.sample.contact_sigma_mm, 0.2 * 0.1) << "the stated uncertainty is why";
    EXPECT_FALSE(o.curve.empty());
  }
  EXPECT_GE(too_noisy, 3);
}

}  // namespace
}  // namespace palp::scan

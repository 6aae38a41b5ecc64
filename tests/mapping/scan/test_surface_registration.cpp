// register_surface on the simulator, checked against the simulated world's truth (read by
// the tests only): a flat and a tilted paper phantom, lattice points off the sample flagged
// while the fit goes on, too few contacts refused, the stop request and a device failure.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "counting_stage.hpp"
#include "expect_throws_message.hpp"
#include "palp/mapping/scan/probe/surface_registration.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::CountingStage;
using testing::edit;
using testing::expected_contact_z_mm;
using ::testing::HasSubstr;
using testing::read_fixture;
using testing::ScanHarness;

// The stop request the procedure leaves set on the devices must outlive them: a flag of the
// whole test program, or one declared before the harness.
const std::atomic<bool> kNever{false};

// Stage positions more than `margin_mm` beyond every ball's edge: there the contact offset
// is the background's (a ball 0.5 mm under the surface stiffens the first touch).
bool clear_of_balls(devices::sim::World& world, double x, double y, double margin_mm) {
  const auto balls = world.inclusion_stage_xy_mm();
  const auto& inclusions = world.config().phantom.inclusions;
  for (std::size_t i = 0; i < balls.size(); ++i) {
    if ((balls[i] - Eigen::Vector2d(x, y)).norm() < 0.5 * inclusions[i].diameter_mm + margin_mm) return false;
  }
  return true;
}

// The full lattice whatever the sample (continuous.registration = "lattice").
const SurfaceRegistrationOptions kFullLattice{.mode = RegistrationMode::kLattice};

SurfaceRegistration registered(ScanHarness& h, const SurfaceRegistrationOptions& options = kFullLattice) {
  auto r = register_surface(h.config(), h.rig(), h.psi(), options, &kNever);
  if (!r) throw std::runtime_error(r.error().describe());
  return std::move(*r);
}

// Where the registration's contact lies at stage (x, y): the untouched surface for contacts
// fitted to curves (probe.method = "curve"), the threshold crossing (sim_truth.hpp) otherwise.
double contact_truth_mm(ScanHarness& h, double x, double y) {
  if (h.config().probe.method == ProbeMethod::kCurve) return h.world().contact_stage_z_mm({x, y});
  return expected_contact_z_mm(h.world(), {x, y}, h.config().probe.contact_threshold_g);
}

// The contact heights and the fitted surface against the simulator's contact definition
// away from the balls, within 0.08 mm. For threshold crossings that is the probe cycle's own
// contact accuracy (test_probe_cycle.cpp: +-10 g of noise on a 3 g threshold, 0.05 mm steps;
// here up to 0.07 mm); the smoothed fit stays within the same bound at and between the lattice
// points (measured 0.035 to 0.07 mm, depending on how much smoothing cross-validation finds in
// 36 noisy heights). Fitted contacts scatter 0.025 mm RMS on 90 kPa (test_probe_curve.cpp): the
// same bound is about 3 sigma for them (measured up to 0.071 mm).
void expect_surface_matches_truth(ScanHarness& h, const SurfaceRegistration& r) {
  constexpr double kWithinMm = 0.08;
  int compared = 0;
  for (const auto& c : r.lattice) {
    if (c.no_contact() || !clear_of_balls(h.world(), c.stage_x_mm, c.stage_y_mm, 3.0)) continue;
    const double truth = contact_truth_mm(h, c.stage_x_mm, c.stage_y_mm);
    EXPECT_NEAR(*c.contact_z_mm, truth, kWithinMm) << "lattice (" << c.ix << ", " << c.iy << ")";
    EXPECT_NEAR(r.surface.height_mm(c.stage_x_mm, c.stage_y_mm), truth, kWithinMm);
    ++compared;
  }
  EXPECT_GE(compared, 10);
  int between = 0;
  for (double x = 12.5; x < 90.0; x += 5.0) {
    for (double y = 12.0; y < 35.0; y += 5.0) {
      if (!clear_of_balls(h.world(), x, y, 4.0)) continue;
      EXPECT_NEAR(r.surface.height_mm(x, y), contact_truth_mm(h, x, y), kWithinMm)
          << "between lattice points at (" << x << ", " << y << ")";
      ++between;
    }
  }
  EXPECT_GE(between, 20);
}

TEST(SurfaceRegistration, TheLatticeSpansTheRegionEdgesIncluded) {
  RegionConfig region;
  region.origin_mm = {10.0, 10.0};
  region.size_mm = {80.0, 25.0};  // 25 is no multiple of 10: 3 intervals of 8.33 mm
  const auto lattice = registration_lattice(region, {}, {});
  ASSERT_EQ(lattice.size(), 9u * 4u);
  EXPECT_DOUBLE_EQ(lattice.front().x_mm, 10.0);
  EXPECT_DOUBLE_EQ(lattice.front().y_mm, 10.0);
  EXPECT_DOUBLE_EQ(lattice[8].x_mm, 90.0);
  EXPECT_DOUBLE_EQ(lattice[9].x_mm, 90.0) << "serpentine: the second row starts where the first ended";
  EXPECT_DOUBLE_EQ(lattice[9].y_mm, 10.0 + 25.0 / 3.0);
  EXPECT_DOUBLE_EQ(lattice.back().y_mm, 35.0);
  EXPECT_DOUBLE_EQ(lattice.back().x_mm, 10.0) << "four rows: the last runs along -x";
  for (std::size_t i = 1; i < lattice.size(); ++i) {
    const double step =
        std::hypot(lattice[i].x_mm - lattice[i - 1].x_mm, lattice[i].y_mm - lattice[i - 1].y_mm);
    EXPECT_LE(step, 10.0 + 1e-12);
  }
  region.size_mm = {0.0, 20.0};  // one column
  EXPECT_EQ(registration_lattice(region, {}, {}).size(), 3u);
}

TEST(SurfaceRegistration, OptionsAreValidatedWithTheKey) {
  for (const double bad : {0.0, 0.4, 201.0, std::nan("")}) {
    PALP_EXPECT_THROWS_MESSAGE(SurfaceRegistrationOptions{.registration_step_mm = bad}.validate(),
                               std::invalid_argument, "continuous.registration_step_mm = ");
  }
  EXPECT_NO_THROW(SurfaceRegistrationOptions{}.validate());
}

TEST(SurfaceRegistration, FlatPaperPhantomMatchesTheTruth) {
  ScanHarness h(read_fixture("paper_phantom.toml"));
  const SurfaceRegistration r = registered(h);
  ASSERT_EQ(r.lattice.size(), 36u);
  EXPECT_EQ(r.contacts(), 36);
  EXPECT_EQ(r.surface.kind(), field::SurfaceKind::kSpline);
  EXPECT_EQ(r.surface.points(), 36);
  expect_surface_matches_truth(h, r);
  EXPECT_LT(r.surface.residual_rms_mm(), 0.05);
  // Each contact fitted to its curve, with the fit's uncertainty: about the scatter.
  const RegistrationAccuracy accuracy = registration_accuracy(r);
  ASSERT_TRUE(accuracy.contact_sigma_median_mm);
  EXPECT_GT(*accuracy.contact_sigma_median_mm, 0.005);
  EXPECT_LT(*accuracy.contact_sigma_median_mm, 0.05);
  EXPECT_EQ(accuracy.contacts, 36);
  EXPECT_GT(r.elapsed_s, 1.0) << "36 searches take rig time";
  // Retracted at the end: nothing touches the tip.
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

// The threshold method registers the crossings, as scans did before curves.
TEST(SurfaceRegistration, FlatPaperPhantomWithThresholdContactsMatchesTheCrossings) {
  ScanHarness h(edit(read_fixture("paper_phantom.toml"), "method = \"curve\"", "method = \"threshold\""));
  const SurfaceRegistration r = registered(h);
  EXPECT_EQ(r.contacts(), 36);
  for (const auto& c : r.lattice) EXPECT_FALSE(c.contact_sigma_mm) << "a crossing states no sigma";
  expect_surface_matches_truth(h, r);
  EXPECT_LT(r.surface.residual_rms_mm(), 0.05);
  EXPECT_FALSE(registration_accuracy(r).contact_sigma_median_mm);
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

TEST(SurfaceRegistration, TiltedPhantomGivesTheTiltAndTheHeights) {
  // Steeper than the fixture's: 8 deg along x is 1.3 mm of height between lattice columns,
  // more than the 1 mm clearance, so the lateral moves must follow the prediction.
  const std::string text = edit(read_fixture("tilted_phantom.toml"), "tilt_x_deg = 2", "tilt_x_deg = 8");
  std::atomic<bool> never{false};
  ScanHarness h(text);
  CountingStage stage(h.rig().stage, 1 << 30, CountingStage::Then::kStop, &never);
  stage.in_contact = [&] { return h.world().contact().contact.in_contact; };
  auto registration = register_surface(h.config(), rig::Rig{stage, h.rig().robot, h.rig().clock}, h.psi(),
                                       kFullLattice, &never);
  ASSERT_TRUE(registration) << registration.error().describe();
  const SurfaceRegistration& r = *registration;
  EXPECT_EQ(r.contacts(), 36);
  EXPECT_EQ(stage.lateral_moves_in_contact(), 0) << "a lateral move dragged the tip through the sample";
  expect_surface_matches_truth(h, r);
  const Eigen::Vector2d truth = testing::true_gradient_at_32_32(h.world());
  const Eigen::Vector2d g = r.surface.gradient(32.0, 32.0);
  EXPECT_GT(std::abs(truth.x()), 0.1) << "the tilt must show";
  EXPECT_NEAR(g.x(), truth.x(), 0.005);
  EXPECT_NEAR(g.y(), truth.y(), 0.005);
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

TEST(SurfaceRegistration, PointsOffTheSampleAreFlaggedAndTheFitGoesOn) {
  // Stage x = 99 puts the tip beyond the strip's end: the last lattice column touches nothing.
  std::string text = edit(read_fixture("paper_phantom.toml"), "size_mm = [80, 25]", "size_mm = [89, 25]");
  // A short search from just below the surface (contact near 23.5 mm), so a miss costs little.
  text = edit(text, "search_range_mm = 15", "search_range_mm = 3");
  text = edit(text, "safe_z_mm = 15", "safe_z_mm = 22");
  ScanHarness h(text);
  const SurfaceRegistration r = registered(h);
  ASSERT_EQ(r.lattice.size(), 10u * 4u);
  int flagged = 0;
  for (const auto& c : r.lattice) {
    EXPECT_EQ(c.no_contact(), c.stage_x_mm > 98.0)
        << "at stage (" << c.stage_x_mm << ", " << c.stage_y_mm << ")";
    flagged += c.no_contact() ? 1 : 0;
  }
  EXPECT_EQ(flagged, 4);
  EXPECT_EQ(r.contacts(), 36);
  EXPECT_EQ(r.surface.points(), 36);
  expect_surface_matches_truth(h, r);
}

TEST(SurfaceRegistration, TooFewContactsAreRefusedRetracted) {
  std::string text = edit(read_fixture("paper_phantom.toml"), "origin_mm = [10, 10]", "origin_mm = [98, 10]");
  text = edit(text, "size_mm = [80, 25]", "size_mm = [1, 25]");
  text = edit(text, "search_range_mm = 15", "search_range_mm = 3");
  text = edit(text, "safe_z_mm = 15", "safe_z_mm = 22");  // 3 mm reach the surface on the sample
  ScanHarness h(text);
  try {
    (void)register_surface(h.config(), h.rig(), h.psi(), kFullLattice, &kNever);
    ADD_FAILURE() << "no exception";
  } catch (const SurfaceRegistrationFailed& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("0 of 8 lattice points")) << e.what();
    EXPECT_THAT(std::string(e.what()), HasSubstr("probe.search_range_mm = 3")) << e.what();
  }
  EXPECT_LE(h.stage_z_mm(), h.config().region.safe_z_mm + 1e-6);
}

TEST(SurfaceRegistration, TheStopRequestEndsItInterruptedAndRetracted) {
  std::atomic<bool> stop{false};
  ScanHarness h(read_fixture("paper_phantom.toml"));
  CountingStage stage(h.rig().stage, 40, CountingStage::Then::kStop, &stop);
  const rig::Rig rig{stage, h.rig().robot, h.rig().clock};
  auto r = register_surface(h.config(), rig, h.psi(), {}, &stop);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, devices::DeviceErrorKind::kInterrupted) << r.error().describe();
  EXPECT_LT(stage.moves(), 60) << "the search ends within a few moves of the stop";
  EXPECT_FALSE(h.world().contact().contact.in_contact);
  // A stop already set moves nothing.
  CountingStage idle(h.rig().stage, 1000, CountingStage::Then::kStop, &stop);
  auto again = register_surface(h.config(), rig::Rig{idle, h.rig().robot, h.rig().clock}, h.psi(), {}, &stop);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().kind, devices::DeviceErrorKind::kInterrupted);
  EXPECT_EQ(idle.moves(), 0);
}

TEST(SurfaceRegistration, EachContactIsToldBeforeTheNextSearchAndAResumeSearchesOnlyTheRest) {
  std::atomic<bool> stop{false};
  ScanHarness h(read_fixture("paper_phantom.toml"));
  CountingStage stage(h.rig().stage, 1 << 30, CountingStage::Then::kStop, &stop);
  std::vector<LatticeContact> told;
  std::vector<int> moves_when_told;
  const auto keep = [&](std::size_t index, const LatticeContact& c) {
    EXPECT_EQ(index, told.size()) << "told in the lattice's order";
    told.push_back(c);
    moves_when_told.push_back(stage.moves());
    if (told.size() == 7) stop.store(true);  // the operator stops it after the seventh
  };
  auto first = register_surface(h.config(), rig::Rig{stage, h.rig().robot, h.rig().clock}, h.psi(),
                                kFullLattice, &stop, {}, keep);
  ASSERT_FALSE(first);
  EXPECT_EQ(first.error().kind, devices::DeviceErrorKind::kInterrupted);
  ASSERT_EQ(told.size(), 7u) << "no search starts after the stop";
  for (std::size_t i = 1; i < moves_when_told.size(); ++i)
    EXPECT_GT(moves_when_told[i], moves_when_told[i - 1]) << "each search told before the next moves";

  h.open();  // a new process: a fresh simulator
  const std::atomic<bool> never{false};
  CountingStage again(h.rig().stage, 1 << 30, CountingStage::Then::kStop, &stop);
  std::vector<std::size_t> searched;
  auto resumed = register_surface(
      h.config(), rig::Rig{again, h.rig().robot, h.rig().clock}, h.psi(), kFullLattice, &never, told,
      [&](std::size_t index, const LatticeContact&) { searched.push_back(index); });
  ASSERT_TRUE(resumed) << resumed.error().describe();
  const SurfaceRegistration& r = *resumed;
  ASSERT_EQ(r.lattice.size(), 36u);
  EXPECT_EQ(r.searched, 36 - static_cast<int>(told.size()));
  ASSERT_EQ(searched.size(), 36u - told.size());
  EXPECT_EQ(searched.front(), told.size()) << "the search goes on from the first point not stored";
  for (const LatticeContact& stored : told) {
    for (const Eigen::Vector2d& target : again.lateral_targets_mm) {
      EXPECT_GT((target - Eigen::Vector2d(stored.stage_x_mm, stored.stage_y_mm)).norm(), 1e-3)
          << "the stage went to stored point (" << stored.ix << ", " << stored.iy << ") again";
    }
  }
  for (std::size_t i = 0; i < told.size(); ++i) EXPECT_EQ(r.lattice[i].contact_z_mm, told[i].contact_z_mm);
  EXPECT_EQ(r.contacts(), 36);
  expect_surface_matches_truth(h, r);
}

TEST(SurfaceRegistration, StoredContactsThatAreNoPrefixOfTheLatticeAreRefusedBeforeAnyMove) {
  std::atomic<bool> unused{false};
  ScanHarness h(read_fixture("paper_phantom.toml"));
  std::vector<LatticeContact> lattice = registration_lattice(h.config().region, h.config().calibration, {});
  std::vector<LatticeContact> found(lattice.begin(), lattice.begin() + 3);
  found[2].ix += 1;
  CountingStage stage(h.rig().stage, 1 << 30, CountingStage::Then::kStop, &unused);
  EXPECT_THROW((void)register_surface(h.config(), rig::Rig{stage, h.rig().robot, h.rig().clock}, h.psi(), {},
                                      &kNever, found),
               std::invalid_argument);
  lattice.push_back(lattice.back());
  EXPECT_THROW((void)register_surface(h.config(), rig::Rig{stage, h.rig().robot, h.rig().clock}, h.psi(), {},
                                      &kNever, lattice),
               std::invalid_argument);
  EXPECT_EQ(stage.moves(), 0);
}

TEST(SurfaceRegistration, ALatticeOverTheMaximumIsRefusedWithItsSize) {
  RegionConfig region;
  region.size_mm = {150.0, 150.0};
  // 301 x 301 = 90,601 contact searches at 0.5 mm.
  EXPECT_EQ(registration_lattice_points(region.size_mm, 0.5), 90601);
  try {
    (void)registration_lattice(region, {}, {.registration_step_mm = 0.5});
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("continuous.registration_step_mm: ")) << e.what();
    EXPECT_THAT(std::string(e.what()), HasSubstr("90601 points (301 x 301)")) << e.what();
  }
  EXPECT_EQ(registration_lattice(region, {}, {.registration_step_mm = 3.125}).size(), 49u * 49u);
}

TEST(SurfaceRegistration, ADeviceFailureComesBackTyped) {
  std::atomic<bool> unused{false};
  ScanHarness h(read_fixture("paper_phantom.toml"));
  CountingStage stage(h.rig().stage, 30, CountingStage::Then::kTimeout, &unused);
  auto r = register_surface(h.config(), rig::Rig{stage, h.rig().robot, h.rig().clock}, h.psi(), {}, &kNever);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, devices::DeviceErrorKind::kTimeout) << r.error().describe();
}

}  // namespace
}  // namespace palp::scan

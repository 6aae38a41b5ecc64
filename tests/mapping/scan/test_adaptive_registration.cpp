// The adaptive surface registration (continuous.registration = "adaptive"): the coarse lattice
// and its scouts, the plane check on contacts made up here, and on the simulator a flat, a
// steep and a curved sample registered against the simulated world's truth (read by the tests
// only), and a resume in either phase.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "counting_stage.hpp"
#include "palp/mapping/scan/probe/surface_registration.hpp"
#include "shaped_phantom.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::CountingStage;
using testing::edit;
using testing::read_fixture;
using testing::ScanHarness;

const std::atomic<bool> kNever{false};
const SurfaceRegistrationOptions kAdaptive{};
const SurfaceRegistrationOptions kFullLattice{.mode = RegistrationMode::kLattice};
const CalibrationConfig kCalibrationNone{};

RegionConfig paper_region() {
  RegionConfig r;
  r.origin_mm = {10.0, 10.0};
  r.size_mm = {80.0, 25.0};
  return r;
}

LatticeContact contact_at(double x_mm, double y_mm, double z_mm, double sigma_mm = 0.02) {
  LatticeContact c;
  c.x_mm = c.stage_x_mm = x_mm;
  c.y_mm = c.stage_y_mm = y_mm;
  c.contact_z_mm = z_mm;
  c.contact_sigma_mm = sigma_mm;
  return c;
}

// The coarse lattice's points with heights from `z(x, y)`.
std::vector<LatticeContact> coarse_with(const std::function<double(double, double)>& z) {
  std::vector<LatticeContact> out = coarse_lattice(paper_region(), {}, kAdaptive);
  for (LatticeContact& c : out) c.contact_z_mm = z(c.stage_x_mm, c.stage_y_mm);
  for (LatticeContact& c : out) c.contact_sigma_mm = 0.02;
  return out;
}

TEST(AdaptiveRegistration, TheCoarseLatticeIsTwoEdgesTheOppositeCornerAndTwoScouts) {
  const std::vector<LatticeContact> coarse = coarse_lattice(paper_region(), {}, kAdaptive);
  // 80 x 25 mm at 10 mm: 8 x 3 intervals in full (36 points), 2 x 2 coarse (40 mm, 12.5 mm).
  ASSERT_EQ(coarse.size(), 8u);
  const auto at = [&](std::size_t i) { return Eigen::Vector2d(coarse[i].stage_x_mm, coarse[i].stage_y_mm); };
  EXPECT_EQ(at(0), Eigen::Vector2d(90.0, 10.0)) << "the far corner of x first";
  EXPECT_EQ(at(1), Eigen::Vector2d(90.0, 10.0 + kScoutMm)) << "a scout along the first edge";
  EXPECT_EQ(at(2), Eigen::Vector2d(90.0 - kScoutMm, 10.0 + kScoutMm)) << "and one across";
  EXPECT_EQ(at(3), Eigen::Vector2d(90.0, 22.5));
  EXPECT_EQ(at(4), Eigen::Vector2d(90.0, 35.0));
  EXPECT_EQ(at(5), Eigen::Vector2d(50.0, 35.0));
  EXPECT_EQ(at(6), Eigen::Vector2d(10.0, 35.0));
  EXPECT_EQ(at(7), Eigen::Vector2d(10.0, 10.0)) << "ends where the first line starts";
  // Every lateral step short enough that the contacts so far predict it (header comment).
  for (std::size_t i = 1; i < coarse.size(); ++i) EXPECT_LE((at(i) - at(i - 1)).norm(), 40.0 + 1e-9);

  // Full whatever the sample, or where the full lattice is no finer than the coarse one, or
  // less than two steps across.
  EXPECT_EQ(coarse_lattice(paper_region(), {}, kFullLattice).size(), 36u);
  RegionConfig small = paper_region();
  small.size_mm = {20.0, 20.0};
  EXPECT_EQ(coarse_lattice(small, {}, kAdaptive).size(), 9u);
  small.size_mm = {80.0, 8.0};
  EXPECT_EQ(coarse_lattice(small, {}, kAdaptive).size(), 18u);
}

TEST(AdaptiveRegistration, ContactsOnATiltedPlaneWithinTheirNoiseLieOnIt) {
  const auto plane = [](double x, double y) { return 23.5 + 0.03 * x - 0.02 * y; };
  std::vector<LatticeContact> coarse = coarse_with(plane);
  const double noise[] = {0.03, -0.02, 0.01, -0.04, 0.02, 0.0, -0.01, 0.03};
  for (std::size_t i = 0; i < coarse.size(); ++i) *coarse[i].contact_z_mm += noise[i];
  const PlaneCheck check = check_plane(coarse, 0.05);
  EXPECT_TRUE(check.on_plane);
  EXPECT_FALSE(check.left_out);
  EXPECT_EQ(check.contacts, 8);
  EXPECT_LT(check.max_residual_mm, 0.05);
}

TEST(AdaptiveRegistration, OneContactOffThePlaneOfTheOthersIsLeftOutAndNamed) {
  std::vector<LatticeContact> coarse = coarse_with([](double, double) { return 23.5; });
  *coarse[5].contact_z_mm += 0.15;  // deeper: a stiff inclusion under it
  const PlaneCheck check = check_plane(coarse, 0.05);
  ASSERT_TRUE(check.on_plane);
  ASSERT_TRUE(check.left_out);
  EXPECT_EQ(*check.left_out, 5u);
  EXPECT_NEAR(check.left_out_mm, 0.15, 1e-9);
  EXPECT_NEAR(check.max_residual_mm, 0.0, 1e-9);

  // The surface is the plane of the others, not bent by it.
  const RegionConfig region = paper_region();
  const SurfaceRegistration r = fit_registration(coarse, 15.0, &region, &kCalibrationNone, &kAdaptive);
  ASSERT_TRUE(r.coarse);
  EXPECT_EQ(r.surface.kind(), field::SurfaceKind::kPlane);
  EXPECT_NEAR(r.surface.height_mm(coarse[5].stage_x_mm, coarse[5].stage_y_mm), 23.5, 1e-9);

  // Two off it: not one plane.
  *coarse[2].contact_z_mm -= 0.15;
  EXPECT_FALSE(check_plane(coarse, 0.05).on_plane);
}

TEST(AdaptiveRegistration, ABendAMissingContactOrTooFewContactsAreNoPlane) {
  // A cylinder of 300 mm across x: 2.7 mm higher in the middle than at the ends of 80 mm.
  const auto cylinder = [](double x, double) { return 23.5 + (x - 50.0) * (x - 50.0) / 600.0; };
  EXPECT_FALSE(check_plane(coarse_with(cylinder), 0.05).on_plane);
  // Across y, 25 mm: 0.26 mm.
  const auto across = [](double, double y) { return 23.5 + (y - 22.5) * (y - 22.5) / 600.0; };
  EXPECT_FALSE(check_plane(coarse_with(across), 0.05).on_plane);
  // A twist: only the corners show it.
  const auto twist = [](double x, double y) { return 23.5 + 0.0004 * (x - 50.0) * (y - 22.5); };
  EXPECT_FALSE(check_plane(coarse_with(twist), 0.05).on_plane);

  std::vector<LatticeContact> missing = coarse_with([](double, double) { return 23.5; });
  missing[3].contact_z_mm.reset();
  EXPECT_FALSE(check_plane(missing, 0.05).on_plane) << "a hole, or an edge off the sample";
  // A curve too noisy to fit touched the surface: the others' plane stands.
  std::vector<LatticeContact> noisy = missing;
  noisy[3].too_noisy = true;
  const PlaneCheck with_noisy = check_plane(noisy, 0.05);
  EXPECT_TRUE(with_noisy.on_plane);
  EXPECT_EQ(with_noisy.contacts, static_cast<int>(noisy.size()) - 1);
  const std::vector<LatticeContact> three = {contact_at(0, 0, 1), contact_at(10, 0, 1), contact_at(0, 10, 1)};
  EXPECT_FALSE(check_plane(three, 0.05).on_plane) << "three points lie on a plane whatever the surface";
}

TEST(AdaptiveRegistration, AContactsOwnSigmaWidensItsTolerance) {
  std::vector<LatticeContact> coarse = coarse_with([](double, double) { return 23.5; });
  const std::size_t off[] = {3, 5, 6};
  for (const std::size_t i : off) *coarse[i].contact_z_mm += i == 5 ? -0.12 : 0.12;
  EXPECT_FALSE(check_plane(coarse, 0.05).on_plane) << "three contacts off by more than the tolerance";
  for (const std::size_t i : off) coarse[i].contact_sigma_mm = 0.05;  // soft silicone scatters that much
  EXPECT_TRUE(check_plane(coarse, 0.05).on_plane) << "within 3 of their own sigmas";
}

// On the simulator.

double surface_error_max_mm(ScanHarness& h, const SurfaceRegistration& r, double margin_mm) {
  // Against the untouched surface away from the balls (a ball 0.5 mm under it stiffens the
  // first touch), over a 5 mm grid of the region.
  const RegionConfig& region = h.config().region;
  const auto balls = h.world().inclusion_stage_xy_mm();
  const auto& inclusions = h.world().config().phantom.inclusions;
  double worst = 0.0;
  for (double x = region.origin_mm[0]; x <= region.origin_mm[0] + region.size_mm[0] + 1e-9; x += 5.0) {
    for (double y = region.origin_mm[1]; y <= region.origin_mm[1] + region.size_mm[1] + 1e-9; y += 5.0) {
      bool clear = true;
      for (std::size_t b = 0; b < balls.size(); ++b)
        clear =
            clear && (balls[b] - Eigen::Vector2d(x, y)).norm() > 0.5 * inclusions[b].diameter_mm + margin_mm;
      if (!clear) continue;
      worst = std::max(worst, std::abs(r.surface.height_mm(x, y) - h.world().contact_stage_z_mm({x, y})));
    }
  }
  return worst;
}

// The adaptive registration through a stage that counts the lateral moves that dragged the tip.
devices::Expected<SurfaceRegistration> watched_registration(ScanHarness& h, int* drags) {
  std::atomic<bool> never{false};
  CountingStage stage(h.rig().stage, 1 << 30, CountingStage::Then::kStop, &never);
  stage.in_contact = [&] { return h.world().contact().contact.in_contact; };
  auto r = register_surface(h.config(), rig::Rig{stage, h.rig().robot, h.rig().clock}, h.psi(), kAdaptive,
                            &kNever);
  *drags = stage.lateral_moves_in_contact();
  return r;
}

TEST(AdaptiveRegistration, AFlatSampleRegistersOnItsCoarseLatticeAsAPlaneInAThirdOfTheTimeOrLess) {
  ScanHarness h(read_fixture("paper_phantom.toml"));
  auto adaptive = register_surface(h.config(), h.rig(), h.psi(), kAdaptive, &kNever);
  ASSERT_TRUE(adaptive) << adaptive.error().describe();
  const SurfaceRegistration& r = *adaptive;
  EXPECT_EQ(r.lattice.size(), 8u);
  EXPECT_EQ(r.contacts(), 8);
  ASSERT_TRUE(r.coarse);
  EXPECT_TRUE(r.coarse->on_plane);
  EXPECT_EQ(r.surface.kind(), field::SurfaceKind::kPlane);
  const double error_mm = surface_error_max_mm(h, r, 3.0);
  EXPECT_LT(error_mm, 0.04) << "the plane within a few of its contacts' 0.02 mm over the whole region";

  ScanHarness full_h(read_fixture("paper_phantom.toml"));
  auto full = register_surface(full_h.config(), full_h.rig(), full_h.psi(), kFullLattice, &kNever);
  ASSERT_TRUE(full) << full.error().describe();
  std::printf("paper phantom: adaptive %zu contacts in %.1f s (surface within %.3f mm), full %zu in %.1f s\n",
              r.lattice.size(), r.elapsed_s, error_mm, full->lattice.size(), full->elapsed_s);
  EXPECT_LT(r.elapsed_s, 0.36 * full->elapsed_s)
      << "8 contacts instead of 36, the first one's blind search in both";
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

TEST(AdaptiveRegistration, ASteepTiltIsFollowedWithoutDraggingTheTip) {
  // 8 deg along x: 5.6 mm of height over the coarse lattice's 40 mm, 0.7 mm over a scout's 5.
  ScanHarness h(edit(read_fixture("tilted_phantom.toml"), "tilt_x_deg = 2", "tilt_x_deg = 8"));
  int drags = 0;
  auto registration = watched_registration(h, &drags);
  ASSERT_TRUE(registration) << registration.error().describe();
  const SurfaceRegistration& r = *registration;
  EXPECT_EQ(r.contacts(), 8);
  ASSERT_TRUE(r.coarse);
  EXPECT_TRUE(r.coarse->on_plane);
  EXPECT_EQ(drags, 0) << "a lateral move dragged the tip through the sample";
  EXPECT_LT(surface_error_max_mm(h, r, 3.0), 0.05);
  const Eigen::Vector2d truth = testing::true_gradient_at_32_32(h.world());
  const Eigen::Vector2d g = r.surface.gradient(32.0, 32.0);
  EXPECT_GT(std::abs(truth.x()), 0.1) << "the tilt must show";
  EXPECT_NEAR(g.x(), truth.x(), 0.002);
  EXPECT_NEAR(g.y(), truth.y(), 0.002);
}

// The shaped sample (shaped_phantom.hpp) as a cylinder of `radius_mm`, over the 28 x 20 mm around
// its crest: a 100 mm one falls 1 mm to the region's edges, where it slopes by 8 degrees; a 40 mm
// one 2.5 mm, at 20 degrees (steeper than a scout's 5 mm allow for, kScoutMm).
std::string cylinder_config(double radius_mm = 100.0) {
  std::string text = read_fixture("paper_phantom.toml");
  text = edit(text, "origin_mm = [10, 10]", "origin_mm = [36, 15]");
  text = edit(text, "size_mm = [80, 25]", "size_mm = [28, 20]");
  return palp::testing::with_shaped_phantom(text, {0.0, "cylinder", radius_mm});
}

TEST(AdaptiveRegistration, ACurvedSampleIsNoPlaneAndGetsTheFullLattice) {
  ScanHarness h(cylinder_config());
  int drags = 0;
  auto registration = watched_registration(h, &drags);
  ASSERT_TRUE(registration) << registration.error().describe();
  const SurfaceRegistration& r = *registration;
  const std::size_t coarse = coarse_lattice(h.config().region, h.config().calibration, kAdaptive).size();
  const std::size_t full = registration_lattice(h.config().region, h.config().calibration, kAdaptive).size();
  ASSERT_TRUE(r.coarse);
  EXPECT_FALSE(r.coarse->on_plane);
  // The full lattice's points the coarse one has not searched, each once.
  EXPECT_GT(r.lattice.size(), coarse);
  EXPECT_LT(r.lattice.size(), coarse + full);
  for (const LatticeContact& f : registration_lattice(h.config().region, h.config().calibration, kAdaptive)) {
    const auto n = std::count_if(r.lattice.begin(), r.lattice.end(), [&](const LatticeContact& c) {
      return std::abs(c.stage_x_mm - f.stage_x_mm) < 1e-6 && std::abs(c.stage_y_mm - f.stage_y_mm) < 1e-6;
    });
    EXPECT_EQ(n, 1) << "full lattice point (" << f.stage_x_mm << ", " << f.stage_y_mm << ")";
  }
  EXPECT_EQ(r.contacts(), static_cast<int>(r.lattice.size()));
  EXPECT_EQ(r.surface.kind(), field::SurfaceKind::kSpline);
  EXPECT_EQ(drags, 0) << "a lateral move dragged the tip through the sample";
  EXPECT_LT(surface_error_max_mm(h, r, 3.0), 0.1) << "the bend followed between the contacts";
  // The contacts away from the balls (whose stiffness deepens a fitted contact) and off the
  // steepest flanks (a vertical stroke on a slope of 10 degrees and more slides), against the
  // untouched surface.
  const auto balls = h.world().inclusion_stage_xy_mm();
  int compared = 0;
  for (const LatticeContact& c : r.lattice) {
    const Eigen::Vector2d p(c.stage_x_mm, c.stage_y_mm);
    const bool near_ball = std::any_of(balls.begin(), balls.end(),
                                       [&](const Eigen::Vector2d& b) { return (b - p).norm() < 8.0; });
    if (near_ball || std::abs(c.stage_x_mm - 50.0) > 10.0) continue;
    EXPECT_NEAR(*c.contact_z_mm, h.world().contact_stage_z_mm({c.stage_x_mm, c.stage_y_mm}), 0.08)
        << "at (" << c.stage_x_mm << ", " << c.stage_y_mm << ")";
    ++compared;
  }
  EXPECT_GE(compared, 3);
}

TEST(AdaptiveRegistration, AResumeInEitherPhaseSearchesOnlyTheRest) {
  // Stopped in the coarse lattice, then in the rest of the full one, on the 40 mm cylinder.
  ScanHarness reference_h(cylinder_config(40.0));
  auto reference =
      register_surface(reference_h.config(), reference_h.rig(), reference_h.psi(), kAdaptive, &kNever);
  ASSERT_TRUE(reference) << reference.error().describe();
  const std::size_t coarse =
      coarse_lattice(reference_h.config().region, reference_h.config().calibration, kAdaptive).size();
  for (const std::size_t stop_after : {std::size_t{4}, coarse + 2}) {
    ScanHarness h(cylinder_config(40.0));
    std::atomic<bool> stop{false};
    std::vector<LatticeContact> told;
    const auto keep = [&](std::size_t index, const LatticeContact& c) {
      EXPECT_EQ(index, told.size());
      told.push_back(c);
      if (told.size() == stop_after) stop.store(true);
    };
    auto first = register_surface(h.config(), h.rig(), h.psi(), kAdaptive, &stop, {}, keep);
    ASSERT_FALSE(first);
    EXPECT_EQ(first.error().kind, devices::DeviceErrorKind::kInterrupted);
    ASSERT_EQ(told.size(), stop_after);
    // The scan's own record of them: what a resumed process gives back.
    const std::vector<LatticeContact> points =
        registration_points(h.config().region, h.config().calibration, kAdaptive, told);
    EXPECT_EQ(points.size(), stop_after < coarse ? coarse : reference->lattice.size())
        << "the rest of the full lattice is known once the coarse one is searched";

    h.open();
    std::vector<std::size_t> searched;
    auto resumed =
        register_surface(h.config(), h.rig(), h.psi(), kAdaptive, &kNever, told,
                         [&](std::size_t index, const LatticeContact&) { searched.push_back(index); });
    ASSERT_TRUE(resumed) << resumed.error().describe();
    EXPECT_EQ(resumed->lattice.size(), reference->lattice.size()) << "stopped after " << stop_after;
    ASSERT_FALSE(searched.empty());
    EXPECT_EQ(searched.front(), stop_after) << "the search goes on from the first point not stored";
    EXPECT_EQ(searched.size(), reference->lattice.size() - stop_after);
    ASSERT_TRUE(resumed->coarse);
    EXPECT_FALSE(resumed->coarse->on_plane);
  }
}

}  // namespace
}  // namespace palp::scan

// ProbeCycle on the in-process simulator, checked against the simulated world's ground
// truth: where the surface is, where the balls are, what the stage does at the force limit.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::expected_contact_z_mm;
using testing::read_fixture;
using testing::ScanHarness;
namespace flags = storage::sample_flags;

// The tip centre of the contact search in stage MPos of ball 0 (the 6.34 mm ball of the
// one-ball fixture).
Eigen::Vector2d ball_xy(devices::sim::World& world) {
  const auto balls = world.inclusion_stage_xy_mm();
  EXPECT_EQ(balls.size(), 3u);
  // The fixture's grid is over the ball with the largest stage x (the smallest ball).
  Eigen::Vector2d best = balls.front();
  for (const auto& b : balls) {
    if (b.x() > best.x()) best = b;
  }
  return best;
}

struct CycleFixture {
  ScanHarness h;
  ProbeCycle cycle;
  explicit CycleFixture(const std::string& text) : h(text), cycle(h.config(), h.rig(), h.psi()) {
    auto set = h.rig().robot.set_configuration(h.psi());
    if (!set) throw std::runtime_error(set.error().describe());
  }
  ProbeOutcome probe(int ix, int iy, double x, double y, bool tare = true) {
    auto out = cycle.probe(ix, iy, x, y, tare);
    if (!out) throw std::runtime_error(out.error().describe());
    return *out;
  }
};

// The threshold method's contact: where the search's force crosses the threshold (the curve
// method's fitted contact is held to the true surface in test_probe_curve.cpp).
TEST(ProbeCycle, ContactHeightMatchesTheFlatSurface) {
  CycleFixture f(::palp::testing::with_threshold_method(read_fixture("test_one_ball.toml")));
  // Background points of the fixture (x = 81 is 6 mm from the ball), then far from the ball.
  for (const auto& [x, y] : {std::pair{81.0, 18.5}, {81.0, 24.5}, {60.0, 15.0}, {60.0, 30.0}}) {
    const ProbeOutcome o = f.probe(0, 0, x, y);
    ASSERT_EQ(o.sample.flags, 0u) << x << ", " << y;
    const double truth = expected_contact_z_mm(f.h.world(), {x, y}, f.h.config().probe.contact_threshold_g);
    EXPECT_NEAR(o.sample.contact_z_mm, truth, 0.08) << "at stage (" << x << ", " << y << ")";
  }
}

TEST(ProbeCycle, TiltedSurfaceIsFoundByTheSearch) {
  // 8 deg along x and 5 along y: 0.28 mm of height per 2 mm step in x, 2 mm across the grid.
  const std::string text = edit(::palp::testing::with_threshold_method(read_fixture("test_one_ball.toml")),
                                "poisson_ratio = 0.5", "poisson_ratio = 0.5\ntilt_x_deg = 8\ntilt_y_deg = 5");
  CycleFixture f(text);
  double lowest = 1e9;
  double highest = -1e9;
  for (const auto& p : f.h.plan().points) {
    const Eigen::Vector2d xy(p.x_mm, p.y_mm);
    if ((xy - ball_xy(f.h.world())).norm() < 5.0) continue;  // background only: the ball stiffens
    const ProbeOutcome o = f.probe(p.ix, p.iy, p.x_mm, p.y_mm, false);
    ASSERT_EQ(o.sample.flags, 0u) << p.x_mm << ", " << p.y_mm;
    const double truth = expected_contact_z_mm(f.h.world(), xy, f.h.config().probe.contact_threshold_g);
    EXPECT_NEAR(o.sample.contact_z_mm, truth, 0.08) << "at stage (" << p.x_mm << ", " << p.y_mm << ")";
    lowest = std::min(lowest, truth);
    highest = std::max(highest, truth);
  }
  EXPECT_GT(highest - lowest, 1.0) << "the tilt must make the surface height vary across the grid";
}

TEST(ProbeCycle, StiffnessOverTheBallIsClearlyAboveTheBackground) {
  CycleFixture f(read_fixture("test_one_ball.toml"));
  const Eigen::Vector2d ball = ball_xy(f.h.world());
  const ProbeOutcome over = f.probe(0, 0, ball.x(), ball.y());
  const ProbeOutcome beside = f.probe(1, 0, ball.x() + 7.0, ball.y());
  const ProbeOutcome far = f.probe(2, 0, ball.x() - 15.0, ball.y());  // between two balls
  ASSERT_EQ(over.sample.flags, 0u);
  ASSERT_EQ(beside.sample.flags, 0u);
  ASSERT_EQ(far.sample.flags, 0u);
  EXPECT_GT(over.sample.stiffness_n_per_mm, 2.0 * beside.sample.stiffness_n_per_mm);
  EXPECT_GT(over.sample.stiffness_n_per_mm, 2.0 * far.sample.stiffness_n_per_mm);
  EXPECT_NEAR(beside.sample.stiffness_n_per_mm, far.sample.stiffness_n_per_mm,
              0.2 * far.sample.stiffness_n_per_mm);
  // The stored record is self-consistent: stiffness = normal force / depth.
  EXPECT_DOUBLE_EQ(over.sample.depth_mm, 0.5);
  EXPECT_NEAR(over.sample.stiffness_n_per_mm, over.sample.normal_force_n / over.sample.depth_mm, 1e-12);
}

TEST(ProbeCycle, ForceLimitRetractsAndFlags) {
  // The ball pushes back ~0.65 N (66 g) at 0.5 mm, the background ~0.22 N (23 g).
  const std::string text =
      edit(read_fixture("test_one_ball.toml"), "safety_force_limit_g = 400", "safety_force_limit_g = 40");
  CycleFixture f(text);
  const Eigen::Vector2d ball = ball_xy(f.h.world());
  const ProbeOutcome o = f.probe(2, 2, ball.x(), ball.y());
  EXPECT_EQ(o.sample.flags & flags::kSafetyLimit, flags::kSafetyLimit);
  EXPECT_FALSE(o.abort_scan) << "policy skip";
  EXPECT_TRUE(std::isnan(o.sample.stiffness_n_per_mm));
  // Retracted: the stage is below (out of) the surface and the tip touches nothing.
  const double surface = f.h.world().contact_stage_z_mm(ball);
  EXPECT_LT(f.h.stage_z_mm(), surface - 0.5);
  EXPECT_FALSE(f.h.world().contact().contact.in_contact);
  // A background point right after is measured normally.
  const ProbeOutcome next = f.probe(5, 2, ball.x() + 6.0, ball.y());
  EXPECT_EQ(next.sample.flags, 0u);
  EXPECT_TRUE(std::isfinite(next.sample.stiffness_n_per_mm));
}

TEST(ProbeCycle, ForceLimitWithAbortPolicyAsksToAbort) {
  std::string text =
      edit(read_fixture("test_one_ball.toml"), "safety_force_limit_g = 400", "safety_force_limit_g = 40");
  text = edit(text, "on_safety_limit = \"skip\"", "on_safety_limit = \"abort\"");
  CycleFixture f(text);
  const Eigen::Vector2d ball = ball_xy(f.h.world());
  const ProbeOutcome o = f.probe(2, 2, ball.x(), ball.y());
  EXPECT_NE(o.sample.flags & flags::kSafetyLimit, 0u);
  EXPECT_TRUE(o.abort_scan);
  EXPECT_LT(f.h.stage_z_mm(), f.h.world().contact_stage_z_mm(ball) - 0.5);
}

TEST(ProbeCycle, NoSurfaceWithinTheSearchRangeIsFlagged) {
  // Stage x = 99 puts the tip beyond the strip's end (K x < 0): nothing to touch.
  std::string text = edit(read_fixture("test_one_ball.toml"), "search_range_mm = 15", "search_range_mm = 3");
  CycleFixture f(text);
  const ProbeOutcome o = f.probe(0, 0, 99.0, 22.5);
  EXPECT_EQ(o.sample.flags, flags::kNoContact);
  EXPECT_TRUE(std::isnan(o.sample.contact_z_mm));
  EXPECT_TRUE(std::isnan(o.sample.stiffness_n_per_mm));
  EXPECT_FALSE(f.h.world().contact().contact.in_contact);
}

TEST(ProbeCycle, TareStoresTheBaselineOutOfContact) {
  CycleFixture f(read_fixture("test_one_ball.toml"));
  const ProbeOutcome o = f.probe(0, 0, 81.0, 18.5, true);
  ASSERT_TRUE(f.cycle.tare_tau_N().has_value());
  // Out of contact the board reads the bending forces of the held psi (Eq. (15) with no
  // wrench) plus the common-mode pretension; 16 readings average the +-10 g noise.
  const Eigen::Vector3d free_tau_g = f.h.world().tau_true_n() / 9.80665e-3;
  ASSERT_FALSE(f.h.world().contact().contact.in_contact);
  const double pretension_g = f.h.world().config().load_cells.pretension_g;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(o.sample.tau_before_g[i], free_tau_g(static_cast<int>(i)) + pretension_g, 8.0) << i;
  }
  // In contact the backbones carry more than the tare (the tissue pushes on the tip).
  double change = 0.0;
  for (std::size_t i = 0; i < 3; ++i)
    change += std::abs(o.sample.tau_contact_g[i] - o.sample.tau_before_g[i]);
  EXPECT_GT(change, 5.0);
}

}  // namespace
}  // namespace palp::scan

// The phantom's curved tops (cylinder, dome) and its yaw on the carriage: the true top height
// and normal at points, the contact along the local normal, the rotation about the corner and
// the balls turned with it.
#include <cmath>
#include <numbers>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "eigen_testing.hpp"
#include "expect_throws_message.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/sim/phantom.hpp"
#include "palp/devices/sim/world.hpp"
#include "palp/devices/sim/world_config_toml.hpp"

namespace palp::devices::sim {
namespace {

using core::ConfigError;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kTip = 1.5e-3;  // m

// A 50 x 35 x 15 mm block (centre (25, 17.5) mm): small enough for radii of tens of mm.
PhantomConfig curved(SurfaceShape shape, double radius_mm) {
  PhantomConfig c;
  c.size_mm = {50.0, 35.0};
  c.modulus_field.relative_std = 0.0;
  c.surface = shape;
  c.surface_radius_mm = radius_mm;
  return c;
}

TEST(PhantomShapes, DomeIsASphereCapThroughTheCentresTop) {
  const Phantom p(curved(SurfaceShape::kDome, 60.0));
  const double R = 60e-3;
  const Vector3d centre(25e-3, 17.5e-3, 15e-3 - R);  // the sphere's centre, under the block's centre
  EXPECT_NEAR(p.surface_height_m(25e-3, 17.5e-3), 15e-3, 1e-15);
  for (const Vector2d& xy : {Vector2d(10e-3, 10e-3), Vector2d(48e-3, 33e-3), Vector2d(25e-3, 2e-3)}) {
    const double r2 = (xy - centre.head<2>()).squaredNorm();
    const double z = p.surface_height_m(xy.x(), xy.y());
    EXPECT_NEAR(z, 15e-3 - (R - std::sqrt(R * R - r2)), 1e-15);
    // The normal points away from the sphere's centre.
    const Vector3d on_top(xy.x(), xy.y(), z);
    EXPECT_MATRIX_NEAR(p.surface_normal_K(xy.x(), xy.y()), (on_top - centre).normalized(), 1e-12);
  }
  EXPECT_NEAR(p.effective_radius_m(kTip), 1.0 / (1.0 / kTip + 1.0 / R), 1e-15);
}

TEST(PhantomShapes, CylinderFallsAlongXOnlyItsAxisAlongY) {
  const Phantom p(curved(SurfaceShape::kCylinder, 50.0));
  const double R = 50e-3, u = 20e-3;
  const double z = p.surface_height_m(25e-3 + u, 5e-3);
  EXPECT_NEAR(z, 15e-3 - (R - std::sqrt(R * R - u * u)), 1e-15);
  EXPECT_NEAR(p.surface_height_m(25e-3 + u, 30e-3), z, 1e-15);  // constant along the axis
  const Vector3d n = p.surface_normal_K(25e-3 + u, 5e-3);
  EXPECT_NEAR(n.y(), 0.0, 1e-15);
  EXPECT_NEAR(n.x(), u / R, 1e-12);  // sin of the angle from the top
  EXPECT_NEAR(p.effective_radius_m(kTip), 1.0 / std::sqrt((1.0 / kTip + 1.0 / R) / kTip), 1e-15);
}

TEST(PhantomShapes, TiltAddsItsSlopeToTheCurve) {
  PhantomConfig c = curved(SurfaceShape::kDome, 80.0);
  c.tilt_x_deg = 3.0;
  c.tilt_y_deg = -2.0;
  const Phantom p(c);
  EXPECT_NEAR(p.surface_height_m(25e-3, 17.5e-3), 15e-3, 1e-15);  // the top at the centre as before
  const Vector3d n = p.surface_normal_K(25e-3, 17.5e-3);          // there the tilted plane's normal
  const double sx = std::tan(core::deg_to_rad(3.0)), sy = std::tan(core::deg_to_rad(-2.0));
  EXPECT_MATRIX_NEAR(n, Vector3d(-sx, -sy, 1.0).normalized(), 1e-12);
  // Away from it, the dome's sag less: z = plane - sag.
  const double u = 15e-3, v = 8e-3, R = 80e-3;
  EXPECT_NEAR(p.surface_height_m(25e-3 + u, 17.5e-3 + v),
              15e-3 + sx * u + sy * v - (R - std::sqrt(R * R - u * u - v * v)), 1e-15);
}

TEST(PhantomShapes, ContactDepthIsAlongTheLocalNormalWithTheEffectiveRadius) {
  const Phantom p(curved(SurfaceShape::kDome, 40.0));
  const double R = 40e-3;
  const Vector3d centre(25e-3, 17.5e-3, 15e-3 - R);
  // 30 degrees from the top, far off vertical: the overlap is the spheres' (R + r - |c - O|).
  const Vector3d dir(std::sin(std::numbers::pi / 6), 0.0, std::cos(std::numbers::pi / 6));
  for (const double d : {0.0, 0.2e-3, 0.8e-3}) {
    const Vector3d c_K = centre + (R + kTip - d) * dir;
    const PhantomContact k = p.contact(c_K, kTip, Vector3d::Zero());
    EXPECT_NEAR(k.penetration_m, d, 1e-12) << d;
    EXPECT_MATRIX_NEAR(k.normal_K, dir, 1e-9);
    EXPECT_MATRIX_NEAR(Vector2d(k.point_K_m), Vector2d((centre + R * dir).head<2>()), 1e-9);
    if (d == 0.0) continue;
    const double r_eff = 1.0 / (1.0 / kTip + 1.0 / R);
    const double chi = std::sqrt(r_eff * d) / k.layer_thickness_m;
    const double f = Phantom::hertz_force_n(120e3, r_eff, d) *
                     Phantom::dimitriadis_factor(Phantom::saturate_chi(chi, 1.2));
    EXPECT_NEAR(k.normal_force_n, f, 1e-12);
    EXPECT_MATRIX_NEAR(Vector3d(k.force_K.normalized()), dir, 1e-9);
  }
  // Measured vertically, the same centre would be deeper by far more than the tolerance.
  const Vector3d c_K = centre + (R + kTip - 0.2e-3) * dir;
  const double vertical = kTip - (c_K.z() - p.surface_height_m(c_K.x(), c_K.y()));
  EXPECT_GT(std::abs(vertical - 0.2e-3), 0.1e-3);
}

TEST(PhantomShapes, BallsSitTheirDepthUnderTheCurvedTop) {
  PhantomConfig c = curved(SurfaceShape::kCylinder, 60.0);
  c.inclusions = {{10.0, 17.5, 6.0, 0.5}};  // 15 mm off the axis, where the top is 2 mm lower
  const Phantom p(c);
  EXPECT_NEAR(p.layer_thickness_m(10e-3, 17.5e-3), 0.5e-3, 1e-12);
  EXPECT_GT(p.stiffness_n_per_m(10e-3, 17.5e-3, 0.5e-3, kTip),
            3.0 * p.stiffness_n_per_m(40e-3, 8e-3, 0.5e-3, kTip));
}

TEST(PhantomShapes, OnASlopeTheLayerIsThinnestAtTheBallsPlace) {
  PhantomConfig c = curved(SurfaceShape::kCylinder, 40.0);
  c.inclusions = {{10.0, 17.5, 6.34, 0.5}};  // 15 mm off the axis: the top slopes by 22 degrees
  const Phantom p(c);
  const auto& b = p.inclusions().front();
  // The ball's centre lies (depth + R_b) below its place along the top's normal there.
  const Eigen::Vector3d place(10e-3, 17.5e-3, p.surface_height_m(10e-3, 17.5e-3));
  EXPECT_MATRIX_NEAR(b.axis_K, p.surface_normal_K(10e-3, 17.5e-3), 1e-15);
  EXPECT_MATRIX_NEAR(b.centre3_K_m, Vector3d(place - (0.5e-3 + 3.17e-3) * b.axis_K), 1e-15);
  EXPECT_NEAR((place - b.centre3_K_m).norm() - b.radius_m, 0.5e-3, 1e-12);
  // The thinnest layer over it is at its place, not R_b tan(22 deg) = 1.3 mm up the slope as a
  // vertical measure would put it.
  double thinnest = 1.0;
  Vector2d at = Vector2d::Zero();
  for (double x = 6e-3; x <= 14e-3; x += 0.05e-3) {
    const double h = p.layer_thickness_m(x, 17.5e-3);
    if (h < thinnest) {
      thinnest = h;
      at = Vector2d(x, 17.5e-3);
    }
  }
  EXPECT_NEAR(at.x(), 10e-3, 0.05e-3);
  EXPECT_NEAR(thinnest, 0.5e-3, 1e-6);
  // Along the axis of the cylinder the top is level: the layer is symmetric about the place.
  EXPECT_NEAR(p.layer_thickness_m(10e-3, 15.5e-3), p.layer_thickness_m(10e-3, 19.5e-3), 1e-12);
}

TEST(PhantomShapes, ARadiusTooSmallForTheSampleIsRefusedWithKeyAndValue) {
  PhantomConfig dome = curved(SurfaceShape::kDome, 30.0);  // the half-diagonal of 50 x 35 is 30.5 mm
  PALP_EXPECT_THROWS_MESSAGE(dome.validate("simulator.phantom"), ConfigError,
                             "simulator.phantom.surface_radius_mm: 30 mm is too small");
  PhantomConfig cylinder = curved(SurfaceShape::kCylinder, 24.0);  // half of 50 is 25 mm
  PALP_EXPECT_THROWS_MESSAGE(cylinder.validate("simulator.phantom"), ConfigError, "24 mm is too small");
  cylinder.surface_radius_mm = 26.0;  // covers the footprint but falls 18.8 mm at its edges
  PALP_EXPECT_THROWS_MESSAGE(cylinder.validate("simulator.phantom"), ConfigError,
                             "surface_radius_mm: 26 mm: the curved, tilted surface leaves the block");
  cylinder.surface_radius_mm = 30.0;  // falls 13.4 mm: thin at the edges, but inside
  EXPECT_NO_THROW(cylinder.validate("simulator.phantom"));
  PhantomConfig plane = curved(SurfaceShape::kPlane, 1.0);  // unused by a plane
  EXPECT_NO_THROW(plane.validate("simulator.phantom"));
  // A ball under a curved top must fit under it there.
  PhantomConfig ball = curved(SurfaceShape::kDome, 40.0);
  ball.inclusions = {{5.0, 17.5, 9.0, 1.5}};  // reaching 9.7 mm down, where the top is 9.6 mm high
  PALP_EXPECT_THROWS_MESSAGE(ball.validate("simulator.phantom"), ConfigError,
                             "inclusions[0].depth_mm: depth + diameter");
}

TEST(PhantomShapes, TheKeysAreReadFromTomlAndAnUnknownSurfaceNamed) {
  const auto read = [](const std::string& text) {
    const toml::table t = toml::parse(text);
    return world_config_from_toml(*t["simulator"].as_table());
  };
  const WorldConfig c =
      read("[simulator.phantom]\nsurface = \"dome\"\nsurface_radius_mm = 120\nyaw_deg = 7\n");
  EXPECT_EQ(c.phantom.surface, SurfaceShape::kDome);
  EXPECT_EQ(c.phantom.surface_radius_mm, 120.0);
  EXPECT_EQ(c.phantom.yaw_deg, 7.0);
  PALP_EXPECT_THROWS_MESSAGE(
      read("[simulator.phantom]\nsurface = \"saddle\"\n"), ConfigError,
      "simulator.phantom.surface: must be one of \"plane\", \"cylinder\", \"dome\", got "
      "\"saddle\"");
  PALP_EXPECT_THROWS_MESSAGE(read("[simulator.phantom]\nyaw_deg = 400\n"), ConfigError,
                             "simulator.phantom.yaw_deg: must be in [-360, 360], got 400");
}

// --- the yaw, in the world --------------------------------------------------------------

// The paper's strip turned by yaw_deg, its corner placed so that its centre is under the
// tip with the stage at the middle of its travel, MPos (50, 25) (the tip is at about (95, 40)
// in S): origin = (95, 40) - (50, 25) - R(yaw) (45, 17.5).
WorldConfig quiet_world(double yaw_deg) {
  WorldConfig c = paper_world_config();
  c.noise.load_cell_g = 0.0;
  c.noise.drift_g = 0.0;
  c.phantom.modulus_field.relative_std = 0.0;
  c.phantom.yaw_deg = yaw_deg;
  const double a = core::deg_to_rad(yaw_deg);
  const Vector2d centre(std::cos(a) * 45.0 - std::sin(a) * 17.5, std::sin(a) * 45.0 + std::cos(a) * 17.5);
  c.phantom.origin_mm = {45.0 - centre.x(), 15.0 - centre.y(), 0.0};
  return c;
}

void hold_probe_configuration(World& world) {
  const core::Configuration psi{core::deg_to_rad(60.0), 0.0};
  const Vector3d q_mm = core::joint_positions(world.robot().parameters(), psi) / core::kMetresPerMillimetre;
  ASSERT_EQ(world.queue_move(Unit::kActuators, q_mm, 300, MoveKind::kFeed), MoveResult::kQueued);
  ASSERT_TRUE(world.finish_motion(Unit::kActuators));
}

void move_stage(World& world, const Vector3d& target_mm) {
  ASSERT_EQ(world.queue_move(Unit::kStage, target_mm, 1200, MoveKind::kFeed), MoveResult::kQueued);
  ASSERT_TRUE(world.finish_motion(Unit::kStage));
}

TEST(PhantomYaw, TheSampleTurnsAboutItsCorner) {
  WorldConfig c = quiet_world(7.0);
  World turned(c);
  c.phantom.yaw_deg = 0.0;
  World straight(c);
  hold_probe_configuration(straight);
  hold_probe_configuration(turned);
  // The corner stays where it was; every other sample point turns about it.
  EXPECT_MATRIX_NEAR(turned.stage_xy_over_sample_mm(Vector2d::Zero()),
                     straight.stage_xy_over_sample_mm(Vector2d::Zero()), 1e-12);
  const double a = core::deg_to_rad(7.0);
  const Vector2d corner = turned.stage_xy_over_sample_mm(Vector2d::Zero());
  const auto balls = turned.inclusion_stage_xy_mm();
  const auto& config = turned.config().phantom.inclusions;
  ASSERT_EQ(balls.size(), config.size());
  for (std::size_t i = 0; i < balls.size(); ++i) {
    const Vector2d b(config[i].x_mm, config[i].y_mm);
    // The stage moves opposite to the sample: MPos = corner - R(yaw) p_K.
    const Vector2d turned_b(std::cos(a) * b.x() - std::sin(a) * b.y(),
                            std::sin(a) * b.x() + std::cos(a) * b.y());
    EXPECT_MATRIX_NEAR(balls[i], Vector2d(corner - turned_b), 1e-9);
    EXPECT_MATRIX_NEAR(turned.sample_xy_under_tip_mm(balls[i]), b, 1e-9);
  }
}

TEST(PhantomYaw, TheTipPressedOverATurnedBallFindsIt) {
  World world(quiet_world(90.0));
  hold_probe_configuration(world);
  const auto balls = world.inclusion_stage_xy_mm();
  const Vector2d& ball = balls[1];  // the 9.51 mm ball at (45, 17.5) in K
  const double z0 = world.contact_stage_z_mm(ball);
  move_stage(world, {ball.x(), ball.y(), z0 + 0.3});
  const ContactTruth over = world.contact();
  ASSERT_TRUE(over.contact.in_contact);
  EXPECT_NEAR(over.contact.penetration_m, 0.3e-3, 1e-6);
  EXPECT_MATRIX_NEAR(Vector2d(over.contact.point_K_m * 1e3), Vector2d(45.0, 17.5), 1e-6);
  EXPECT_LT(over.contact.layer_thickness_m, 0.6e-3);  // the ball under it
  // The stage 5 mm along +x puts the tip 5 mm along S's -x over the sample, which is K's +y
  // at 90 degrees: still the sample, off the ball.
  move_stage(world, {ball.x() + 5.0, ball.y(), world.contact_stage_z_mm({ball.x() + 5.0, ball.y()}) + 0.3});
  const ContactTruth beside = world.contact();
  EXPECT_MATRIX_NEAR(Vector2d(beside.contact.point_K_m * 1e3), Vector2d(45.0, 22.5), 1e-6);
}

TEST(PhantomYaw, TiltTurnsWithTheSample) {
  WorldConfig c = quiet_world(90.0);
  c.phantom.tilt_x_deg = 5.0;  // rises along K's x, which is the stage's y at 90 degrees
  World world(c);
  hold_probe_configuration(world);
  const Vector2d at = world.stage_xy_over_sample_mm({45.0, 17.5});
  // The stage moving +y moves the sample point under the tip along K's -x: the top falls
  // there, so the contact Z rises by tan(5 deg) per mm; along the stage's x it stays.
  const double z = world.contact_stage_z_mm(at);
  EXPECT_NEAR(world.contact_stage_z_mm(at + Vector2d(0.0, 10.0)) - z, 10.0 * std::tan(core::deg_to_rad(5.0)),
              1e-6);
  EXPECT_NEAR(world.contact_stage_z_mm(at + Vector2d(10.0, 0.0)) - z, 0.0, 1e-6);
  // The normal in B is the tilted one turned with the sample.
  move_stage(world, {at.x(), at.y(), z + 0.2});
  const ContactTruth t = world.contact();
  ASSERT_TRUE(t.contact.in_contact);
  EXPECT_NEAR(t.contact.penetration_m, 0.2e-3 * std::cos(core::deg_to_rad(5.0)), 1e-6);
}

TEST(PhantomYaw, ContactZOnADomeTouchesItAlongTheNormal) {
  WorldConfig c = quiet_world(-20.0);
  c.phantom.surface = SurfaceShape::kDome;
  c.phantom.surface_radius_mm = 120.0;  // falls 10 mm at the 90 x 35 strip's corners
  c.phantom.inclusions.clear();         // the largest would not fit under the lower top
  World world(c);
  hold_probe_configuration(world);
  for (const Vector2d& k : {Vector2d(45.0, 17.5), Vector2d(20.0, 8.0), Vector2d(75.0, 30.0)}) {
    const Vector2d at = world.stage_xy_over_sample_mm(k);
    const double z = world.contact_stage_z_mm(at);
    move_stage(world, {at.x(), at.y(), z});
    EXPECT_NEAR(world.contact().contact.penetration_m, 0.0, 1e-9) << k.transpose();
    move_stage(world, {at.x(), at.y(), z + 0.4});
    const ContactTruth t = world.contact();
    // A vertical push of 0.4 mm is 0.4 n_z along the normal, less the curvature's O(d^2 / R).
    const double n_z = world.phantom().surface_normal_K(k.x() * 1e-3, k.y() * 1e-3).z();
    EXPECT_NEAR(t.contact.penetration_m, 0.4e-3 * n_z, 0.01e-3) << k.transpose();
  }
}

}  // namespace
}  // namespace palp::devices::sim

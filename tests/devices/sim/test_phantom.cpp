#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "palp/devices/sim/phantom.hpp"

namespace palp::devices::sim {
namespace {

PhantomConfig plain() {
  PhantomConfig c;
  c.modulus_field.relative_std = 0.0;
  return c;
}

TEST(Phantom, HertzForceMatchesAHandComputation) {
  // E = 90 kPa, nu = 0.5: E* = 120 kPa; R = 1.5 mm, d = 0.5 mm.
  // (4/3) * 120e3 * sqrt(1.5e-3) * (0.5e-3)^1.5 = 160e3 * 0.0387298 * 1.118034e-5 = 0.0692820 N
  EXPECT_NEAR(Phantom::hertz_force_n(120e3, 1.5e-3, 0.5e-3), 0.0692820, 1e-6);
  EXPECT_EQ(Phantom::hertz_force_n(120e3, 1.5e-3, -1e-4), 0.0);
}

TEST(Phantom, DimitriadisPolynomialAndItsSaturation) {
  // 1 + 1.133/2 + 1.283/4 + 0.769/8 + 0.0975/16
  EXPECT_NEAR(Phantom::dimitriadis_factor(0.5), 1.98946875, 1e-12);
  EXPECT_NEAR(Phantom::dimitriadis_factor(0.0), 1.0, 1e-15);
  EXPECT_NEAR(Phantom::saturate_chi(0.3, 1.2), 0.3, 0.3 * 0.001);  // ~identity well below chi_max
  double prev = 0.0;
  for (double chi = 0.1; chi < 50.0; chi *= 1.5) {
    const double s = Phantom::saturate_chi(chi, 1.2);
    EXPECT_GT(s, prev);
    EXPECT_LT(s, 1.2);
    prev = s;
  }
  EXPECT_NEAR(Phantom::saturate_chi(1e4, 1.2), 1.2, 1e-6);
}

TEST(Phantom, LayerThicknessOverABall) {
  PhantomConfig c = plain();
  c.inclusions = {{45.0, 17.5, 12.69, 0.5}};
  const Phantom p(c);
  const double Rb = 12.69e-3 / 2, h0 = 0.5e-3;
  EXPECT_NEAR(p.layer_thickness_m(45e-3, 17.5e-3), h0, 1e-12);
  const double rho = 3e-3;
  EXPECT_NEAR(p.layer_thickness_m(45e-3 + rho, 17.5e-3), h0 + Rb - std::sqrt(Rb * Rb - rho * rho), 1e-12);
  EXPECT_NEAR(p.layer_thickness_m(10e-3, 5e-3), 15e-3, 1e-12);  // full thickness away from the ball
}

TEST(Phantom, NormalForceIsHertzTimesTheThinLayerFactor) {
  const Phantom p(plain());
  const double R = 1.5e-3, d = 0.5e-3, h = 15e-3;
  const double chi = std::sqrt(R * d) / h;
  const double expected =
      Phantom::hertz_force_n(120e3, R, d) * Phantom::dimitriadis_factor(Phantom::saturate_chi(chi, 1.2));
  EXPECT_NEAR(p.normal_force_n(30e-3, 10e-3, d, R), expected, 1e-12);
  EXPECT_NEAR(p.stiffness_n_per_m(30e-3, 10e-3, d, R), expected / d, 1e-9);
}

TEST(Phantom, InclusionRaisesLocalStiffnessSeveralTimes) {
  PhantomConfig c = plain();
  c.inclusions = {{20.0, 17.5, 6.34, 0.5}, {45.0, 17.5, 9.51, 0.5}, {70.0, 17.5, 12.69, 0.5}};
  const Phantom p(c);
  const double R = 1.5e-3, d = 0.5e-3;
  const double background = p.stiffness_n_per_m(8e-3, 5e-3, d, R);
  std::vector<double> peaks;
  for (const auto& b : p.inclusions()) {
    peaks.push_back(p.stiffness_n_per_m(b.centre_K_m.x(), b.centre_K_m.y(), d, R));
    EXPECT_GT(peaks.back(), 3.0 * background);
    // Stiffness falls off away from the centre, later for larger balls.
    EXPECT_LT(p.stiffness_n_per_m(b.centre_K_m.x() + 2e-3, b.centre_K_m.y(), d, R), peaks.back());
  }
  EXPECT_NEAR(peaks[0], peaks[2], 1e-9 * peaks[0]);  // equal depth, equal peak height
  const double off = 2.5e-3;
  EXPECT_LT(p.stiffness_n_per_m(20e-3 + off, 17.5e-3, d, R), p.stiffness_n_per_m(70e-3 + off, 17.5e-3, d, R));
  // A few tens of grams at most over a ball at 0.5 mm (1 g = 9.80665e-3 N).
  EXPECT_LT(peaks[0] * d / 9.80665e-3, 60.0);
}

TEST(Phantom, TiltChangesSurfaceHeightAndNormal) {
  PhantomConfig c = plain();
  c.tilt_x_deg = 3.0;
  c.tilt_y_deg = -2.0;
  const Phantom p(c);
  const double dx = 10e-3, dy = 5e-3;
  EXPECT_NEAR(p.surface_height_m(45e-3, 17.5e-3), 15e-3, 1e-12);  // through the centre
  EXPECT_NEAR(p.surface_height_m(45e-3 + dx, 17.5e-3 + dy) - p.surface_height_m(45e-3, 17.5e-3),
              std::tan(3.0 * std::numbers::pi / 180) * dx - std::tan(2.0 * std::numbers::pi / 180) * dy,
              1e-12);
  const Eigen::Vector3d n = p.surface_normal_K(50e-3, 20e-3);
  EXPECT_NEAR(n.norm(), 1.0, 1e-12);
  EXPECT_LT(n.x(), 0.0);
  EXPECT_GT(n.y(), 0.0);
  // A sphere lowered onto the tilted plane touches it at a distance R along the normal.
  const Eigen::Vector3d foot(50e-3, 20e-3, p.surface_height_m(50e-3, 20e-3));
  const auto touching = p.contact(foot + n * 1.5e-3, 1.5e-3, Eigen::Vector3d::Zero());
  EXPECT_NEAR(touching.penetration_m, 0.0, 1e-12);
  const auto pressed = p.contact(foot + n * 1.0e-3, 1.5e-3, Eigen::Vector3d::Zero());
  EXPECT_NEAR(pressed.penetration_m, 0.5e-3, 1e-12);
  EXPECT_NEAR(pressed.force_K.normalized().dot(n), 1.0, 1e-12);
}

TEST(Phantom, ContactForceAndFriction) {
  const Phantom p(plain());
  const Eigen::Vector3d above(30e-3, 10e-3, 15e-3 + 1.6e-3);
  EXPECT_FALSE(p.contact(above, 1.5e-3, Eigen::Vector3d::Zero()).in_contact);
  const Eigen::Vector3d c(30e-3, 10e-3, 15e-3 + 1.0e-3);
  const auto still = p.contact(c, 1.5e-3, Eigen::Vector3d::Zero());
  ASSERT_TRUE(still.in_contact);
  EXPECT_NEAR(still.penetration_m, 0.5e-3, 1e-12);
  EXPECT_EQ(still.friction_force_K.norm(), 0.0);
  const auto sliding = p.contact(c, 1.5e-3, Eigen::Vector3d(5e-3, 0, 0));  // sphere moves +x
  EXPECT_NEAR(sliding.friction_force_K.x(), -0.3 * sliding.normal_force_n, 1e-6 * sliding.normal_force_n);
  EXPECT_NEAR(sliding.friction_force_K.z(), 0.0, 1e-15);
  EXPECT_FALSE(p.contact(Eigen::Vector3d(-5e-3, 10e-3, 15e-3), 1.5e-3, Eigen::Vector3d::Zero()).in_contact);
}

TEST(Phantom, RandomModulusFieldStatisticsAndSeed) {
  PhantomConfig c;
  c.modulus_field = {0.03, 3.0, 256, 11};
  c.size_mm = {400.0, 400.0};
  const Phantom p(c);
  double sum = 0, sum2 = 0, cross_near = 0, cross_far = 0;
  int n = 0;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) {
      const double x = 10e-3 * i, y = 10e-3 * j;  // 10 mm apart: nearly independent
      const double f = p.field(x, y);
      sum += f;
      sum2 += f * f;
      cross_near += f * p.field(x + 0.6e-3, y);  // 0.2 l: correlation exp(-0.02)
      cross_far += f * p.field(x + 15e-3, y);    // 5 l: ~0
      ++n;
    }
  }
  const double mean = sum / n, var = sum2 / n;
  EXPECT_LT(std::abs(mean), 0.01);
  EXPECT_NEAR(std::sqrt(var), 0.03, 0.006);
  EXPECT_GT(cross_near / n / var, 0.9);
  EXPECT_LT(std::abs(cross_far / n / var), 0.25);
  const Phantom same(c);
  EXPECT_EQ(same.field(12.3e-3, 4.5e-3), p.field(12.3e-3, 4.5e-3));
  c.modulus_field.seed = 12;
  const Phantom other(c);
  EXPECT_NE(other.field(12.3e-3, 4.5e-3), p.field(12.3e-3, 4.5e-3));
  EXPECT_NEAR(p.modulus_pa(1e-3, 2e-3), 90e3 * (1 + p.field(1e-3, 2e-3)), 1e-9);
}

}  // namespace
}  // namespace palp::devices::sim

#include "palp/core/indentation.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "expect_throws_message.hpp"

namespace palp::core {
namespace {

IndentedSample silicone(double thickness_m, bool bonded = true) {
  IndentedSample s;
  s.tip_radius_m = 1.5e-3;
  s.poisson_ratio = 0.5;
  s.thickness_m = thickness_m;
  s.bonded = bonded;
  return s;
}

TEST(Indentation, HalfSpaceIsHertz) {
  const IndentedSample s = silicone(std::numeric_limits<double>::infinity());
  // (16/9) E sqrt(R) d^(3/2) for nu = 0.5, by hand: 90 kPa, R = 1.5 mm, d = 0.5 mm.
  const double by_hand = 16.0 / 9.0 * 90e3 * std::sqrt(1.5e-3) * std::pow(0.5e-3, 1.5);
  EXPECT_NEAR(indentation_force_n(s, 90e3, 0.5e-3), by_hand, 1e-12);
  EXPECT_DOUBLE_EQ(thin_layer_factor(s, 0.5e-3), 1.0);
  EXPECT_EQ(indentation_force_n(s, 90e3, 0.0), 0.0);
  EXPECT_EQ(indentation_force_n(s, 90e3, -1e-4), 0.0);
}

TEST(Indentation, PoissonRatioEntersHertz) {
  IndentedSample s = silicone(std::numeric_limits<double>::infinity());
  s.poisson_ratio = 0.3;
  const double by_hand = 4.0 / 3.0 * 90e3 / (1.0 - 0.09) * std::sqrt(1.5e-3) * std::pow(0.5e-3, 1.5);
  EXPECT_NEAR(indentation_force_n(s, 90e3, 0.5e-3), by_hand, 1e-12);
}

TEST(Indentation, ThinLayerFactorIsDimitriadis) {
  // chi = sqrt(1.5 mm x 0.5 mm) / 15 mm = 0.0577.
  const double chi = std::sqrt(1.5e-3 * 0.5e-3) / 15e-3;
  const double bonded =
      1 + 1.133 * chi + 1.283 * chi * chi + 0.769 * std::pow(chi, 3) + 0.0975 * std::pow(chi, 4);
  const double loose =
      1 + 0.884 * chi + 0.781 * chi * chi + 0.386 * std::pow(chi, 3) + 0.0048 * std::pow(chi, 4);
  EXPECT_NEAR(thin_layer_factor(silicone(15e-3), 0.5e-3), bonded, 1e-12);
  EXPECT_NEAR(thin_layer_factor(silicone(15e-3, false), 0.5e-3), loose, 1e-12);
  EXPECT_GT(bonded, loose);  // a bonded layer is held at its base: stiffer
}

TEST(Indentation, ChiIsHeldAtTheCorrectionsRange) {
  // R d = 0.75 mm^2: chi = 0.866 / h. h = 0.5 mm gives 1.73, held at 1.
  const double at_one = 1 + 1.133 + 1.283 + 0.769 + 0.0975;
  EXPECT_NEAR(thin_layer_factor(silicone(0.5e-3), 0.5e-3), at_one, 1e-12);
  EXPECT_NEAR(thin_layer_factor(silicone(0.2e-3), 0.5e-3), at_one, 1e-12);
}

// d(F/E)/dd against central differences, in the Hertz region, the corrected region and past the
// hold.
TEST(Indentation, DerivativeMatchesFiniteDifferences) {
  for (const double h : {std::numeric_limits<double>::infinity(), 10e-3, 2e-3, 0.6e-3}) {
    for (const bool bonded : {true, false}) {
      const IndentedSample s = silicone(h, bonded);
      for (const double d : {0.05e-3, 0.3e-3, 0.5e-3, 1.2e-3}) {
        const double chi = std::sqrt(s.tip_radius_m * d) / h;
        if (std::abs(chi - kMaxChi) < 0.02) continue;  // the hold's kink
        double analytic = 0.0;
        (void)force_per_modulus_m2(s, d, &analytic);
        const double step = 1e-9;
        const double numeric =
            (force_per_modulus_m2(s, d + step) - force_per_modulus_m2(s, d - step)) / (2.0 * step);
        EXPECT_NEAR(analytic, numeric, 1e-6 * std::abs(numeric))
            << "h " << h << " d " << d << " bonded " << bonded;
      }
    }
  }
}

TEST(Indentation, ModulusFromForceInvertsTheForce) {
  const IndentedSample s = silicone(12e-3);
  for (const double e : {30e3, 90e3, 200e3}) {
    const double f = indentation_force_n(s, e, 0.5e-3);
    EXPECT_NEAR(modulus_from_force_pa(s, f, 0.5e-3), e, 1e-9 * e);
  }
  PALP_EXPECT_THROWS_MESSAGE(modulus_from_force_pa(s, 0.1, 0.0), std::invalid_argument,
                             "depth must be positive, got 0");
}

TEST(Indentation, ValidateNamesTheField) {
  IndentedSample s = silicone(10e-3);
  s.tip_radius_m = 0.0;
  PALP_EXPECT_THROWS_MESSAGE(s.validate(), std::invalid_argument, "tip_radius_m must be positive, got 0");
  s = silicone(10e-3);
  s.poisson_ratio = 0.7;
  PALP_EXPECT_THROWS_MESSAGE(s.validate(), std::invalid_argument,
                             "poisson_ratio must be in [0, 0.5], got 0.7");
  s = silicone(-1.0);
  PALP_EXPECT_THROWS_MESSAGE(s.validate(), std::invalid_argument, "thickness_m must be positive, got -1");
}

}  // namespace
}  // namespace palp::core

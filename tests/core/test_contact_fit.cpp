#include "palp/core/contact_fit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "palp/core/indentation.hpp"

namespace palp::core {
namespace {

IndentedSample silicone(double thickness_m) {
  IndentedSample s;
  s.tip_radius_m = 1.5e-3;
  s.thickness_m = thickness_m;
  return s;
}

// A stroke from `z0` to `z1` in `n` readings over a surface at z_c, with uniform noise of
// half-width `noise_n` on a baseline `b`.
std::vector<CurvePoint> curve(const IndentedSample& s, double e_pa, double z_c, double b, double z0,
                              double z1, int n, double noise_n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-noise_n, noise_n);
  std::vector<CurvePoint> out;
  for (int i = 0; i < n; ++i) {
    const double z = z0 + (z1 - z0) * i / (n - 1);
    out.push_back({z, b + indentation_force_n(s, e_pa, z - z_c) + u(rng)});
  }
  return out;
}

TEST(ContactFit, RecoversContactAndModulusOfAnExactCurve) {
  const IndentedSample s = silicone(15e-3);
  const auto c = curve(s, 90e3, 10.3e-3, 0.004, 9.8e-3, 11.1e-3, 40, 0.0, 1);
  const ContactFit fit = fit_contact(c, s);
  ASSERT_TRUE(fit.fitted()) << to_string(fit.status);
  EXPECT_NEAR(fit.z_contact_m, 10.3e-3, 1e-7);
  EXPECT_NEAR(fit.modulus_pa, 90e3, 90.0);
  EXPECT_NEAR(fit.baseline_n, 0.004, 1e-6);
  EXPECT_LT(fit.rms_n, 1e-6);
  EXPECT_GT(fit.contact_readings, 20);
  EXPECT_NEAR(fit.max_depth_m, 0.8e-3, 1e-7);
}

// Noise of a few grams: each fit scatters, the fits centre on the truth, and the stated
// uncertainty of the contact is the scatter's size.
TEST(ContactFit, NoisyCurvesAreUnbiasedAndTheirUncertaintyIsHonest) {
  const IndentedSample s = silicone(12e-3);
  for (const double e : {30e3, 90e3, 200e3}) {
    std::vector<double> moduli, errors_m, sigmas_m;
    for (unsigned seed = 0; seed < 200; ++seed) {
      const auto c = curve(s, e, 10.0e-3, -0.01, 9.3e-3, 10.75e-3, 48, 0.004, seed);
      const ContactFit fit = fit_contact(c, s);
      ASSERT_TRUE(fit.fitted()) << e << " seed " << seed << " " << to_string(fit.status);
      moduli.push_back(fit.modulus_pa);
      errors_m.push_back(fit.z_contact_m - 10.0e-3);
      sigmas_m.push_back(fit.contact_sigma_m);
    }
    std::sort(moduli.begin(), moduli.end());
    EXPECT_NEAR(moduli[moduli.size() / 2], e, 0.02 * e) << "median modulus at " << e;
    double mean = 0.0, ms = 0.0, sigma = 0.0;
    for (std::size_t i = 0; i < errors_m.size(); ++i) {
      mean += errors_m[i] / errors_m.size();
      ms += errors_m[i] * errors_m[i] / errors_m.size();
      sigma += sigmas_m[i] / sigmas_m.size();
    }
    const double rms = std::sqrt(ms);
    EXPECT_LT(std::abs(mean), 0.01e-3) << "contact bias at " << e;
    EXPECT_LT(rms, 0.03e-3) << "contact scatter at " << e;
    EXPECT_GT(sigma, 0.5 * rms) << e;
    EXPECT_LT(sigma, 2.0 * rms) << e;
  }
}

TEST(ContactFit, ACurveThatNeverRisesHasNoContact) {
  const IndentedSample s = silicone(12e-3);
  // The surface lies past the stroke's end: noise only.
  const auto c = curve(s, 90e3, 20e-3, 0.0, 9.3e-3, 10.75e-3, 48, 0.004, 3);
  const ContactFit fit = fit_contact(c, s);
  EXPECT_EQ(fit.status, ContactFitStatus::kNoContact);
}

TEST(ContactFit, AContactAtTheLastReadingsIsNoContact) {
  const IndentedSample s = silicone(12e-3);
  // Touched only in the last 3 readings: too few to fit a law to.
  const auto c = curve(s, 2e6, 10.7e-3, 0.0, 9.3e-3, 10.75e-3, 48, 0.0, 3);
  ContactFitOptions options;
  options.min_rise_n = 1e-4;
  const ContactFit fit = fit_contact(c, s, options);
  EXPECT_EQ(fit.status, ContactFitStatus::kNoContact);
  EXPECT_LT(fit.contact_readings, options.min_contact_readings);
}

TEST(ContactFit, ACurveDrownedInNoiseIsTooNoisy) {
  const IndentedSample s = silicone(12e-3);
  // 30 kPa rises ~0.05 N over the stroke; +-0.1 N of noise hides its shape.
  const auto c = curve(s, 30e3, 10.0e-3, 0.0, 9.3e-3, 10.75e-3, 48, 0.1, 5);
  ContactFitOptions options;
  options.min_rise_n = 0.0;
  const ContactFit fit = fit_contact(c, s, options);
  EXPECT_EQ(fit.status, ContactFitStatus::kTooNoisy) << to_string(fit.status) << " rms " << fit.rms_n;
}

// Each reading as noisy as that of a curve the residual rule refuses (its RMS a third of the
// rise), but 25 times as many of them, as a slow stroke takes: the contact is known to a few
// micrometres and the curve is fitted. With 48 such readings it is refused.
TEST(ContactFit, ManyNoisyReadingsPlaceTheContactAndAreFitted) {
  const IndentedSample s = silicone(12e-3);
  const double rise_n = indentation_force_n(s, 30e3, 0.75e-3);
  const double noise_n = 0.6 * rise_n;  // uniform: RMS 0.35 of the rise
  const auto few = curve(s, 30e3, 10.0e-3, 0.0, 9.3e-3, 10.75e-3, 48, noise_n, 3);
  EXPECT_EQ(fit_contact(few, s).status, ContactFitStatus::kTooNoisy);
  const auto many = curve(s, 30e3, 10.0e-3, 0.0, 9.3e-3, 10.75e-3, 1200, noise_n, 3);
  const ContactFit fit = fit_contact(many, s);
  ASSERT_TRUE(fit.fitted()) << to_string(fit.status) << ", rms " << fit.rms_n << " N, rise " << rise_n
                            << " N";
  EXPECT_GT(fit.rms_n, 0.25 * rise_n) << "each reading as noisy as the refused curve's";
  EXPECT_NEAR(fit.z_contact_m, 10.0e-3, 3.0 * fit.contact_sigma_m + 1e-6);
  EXPECT_NEAR(fit.modulus_pa, 30e3, 0.2 * 30e3);  // one draw of such noise: 33 kPa
}

TEST(ContactFit, TooShortACurveIsNoContact) {
  const IndentedSample s = silicone(12e-3);
  const std::vector<CurvePoint> c = {{1e-3, 0.0}, {1.1e-3, 0.01}};
  EXPECT_EQ(fit_contact(c, s).status, ContactFitStatus::kNoContact);
}

TEST(ContactFit, ForceAtDepthIsReadOffTheMeasuredCurve) {
  const IndentedSample s = silicone(15e-3);
  const auto c = curve(s, 90e3, 10.3e-3, 0.004, 9.8e-3, 11.1e-3, 60, 0.0, 1);
  const ContactFit fit = fit_contact(c, s);
  ASSERT_TRUE(fit.fitted());
  const double expected = indentation_force_n(s, 90e3, 0.5e-3);
  EXPECT_NEAR(force_at_depth_n(c, fit, 0.5e-3, 0.1e-3), expected, 1e-4 * expected);
  // Past the curve's end: not read off.
  EXPECT_TRUE(std::isnan(force_at_depth_n(c, fit, 0.9e-3, 0.1e-3)));
  ContactFit refused = fit;
  refused.status = ContactFitStatus::kTooNoisy;
  EXPECT_TRUE(std::isnan(force_at_depth_n(c, refused, 0.5e-3, 0.1e-3)));
}

// The measured curve, not the model: a curve stiffer at depth than Hertz (a hard inclusion
// under the cover) reads its own force there, wherever the fit put the contact.
TEST(ContactFit, ForceAtDepthFollowsTheDataWhereTheModelDoesNot) {
  const IndentedSample s = silicone(15e-3);
  const auto measured = [&](double z) {
    const double extra = z > 10.72e-3 ? 300.0 * (z - 10.72e-3) : 0.0;  // +0.3 N/mm beyond 0.42 mm
    return indentation_force_n(s, 90e3, z - 10.3e-3) + extra;
  };
  std::vector<CurvePoint> c;
  for (int i = 0; i < 60; ++i) {
    const double z = 9.8e-3 + 1.3e-3 * i / 59;
    c.push_back({z, measured(z)});
  }
  const ContactFit fit = fit_contact(c, s);
  ASSERT_TRUE(fit.fitted());
  const double z_t = fit.z_contact_m + 0.5e-3;
  const double model = fit.modulus_pa * force_per_modulus_m2(s, 0.5e-3);
  const double read = force_at_depth_n(c, fit, 0.5e-3, 0.05e-3);
  EXPECT_NEAR(read, measured(z_t) - fit.baseline_n, 2e-3 * measured(z_t));
  EXPECT_GT(std::abs(read - model), 0.01 * read);  // the model alone would say otherwise
}

// With the contact given (a scan's surface through its contacts), the baseline and the modulus
// are the linear part of the fit: exact on an exact curve, and a contact given 0.02 mm late
// makes the modulus read high by about 1.5 x 0.02 / 0.8 of the deepest indentation.
TEST(ContactFitAtContact, GivesTheModulusAndBaselineAtTheContactItIsGiven) {
  const IndentedSample s = silicone(15e-3);
  const auto c = curve(s, 90e3, 10.3e-3, 0.004, 9.8e-3, 11.1e-3, 40, 0.0, 1);
  const ContactFit at = fit_at_contact(c, s, 10.3e-3, 3e-6);
  ASSERT_TRUE(at.fitted()) << to_string(at.status);
  EXPECT_NEAR(at.modulus_pa, 90e3, 1.0);
  EXPECT_NEAR(at.baseline_n, 0.004, 1e-9);
  EXPECT_DOUBLE_EQ(at.z_contact_m, 10.3e-3);
  EXPECT_DOUBLE_EQ(at.contact_sigma_m, 3e-6);
  EXPECT_NEAR(force_at_depth_n(c, at, 0.5e-3, 0.05e-3), indentation_force_n(s, 90e3, 0.5e-3), 1e-6);
  const ContactFit late = fit_at_contact(c, s, 10.32e-3, 3e-6);
  ASSERT_TRUE(late.fitted());
  EXPECT_GT(late.modulus_pa, 1.02 * 90e3);
  EXPECT_LT(late.modulus_pa, 1.10 * 90e3);
}

TEST(ContactFitAtContact, RefusesACurveWithoutContactAndAFiniteContactIsRequired) {
  const IndentedSample s = silicone(15e-3);
  // Baseline only: the surface lies beyond the stroke.
  const auto flat = curve(s, 90e3, 12e-3, 0.004, 9.8e-3, 11.1e-3, 40, 0.002, 2);
  EXPECT_EQ(fit_at_contact(flat, s, 10.3e-3, 3e-6).status, ContactFitStatus::kNoContact);
  const auto c = curve(s, 90e3, 10.3e-3, 0.004, 9.8e-3, 11.1e-3, 40, 0.0, 1);
  EXPECT_THROW((void)fit_at_contact(c, s, std::nan(""), 3e-6), std::invalid_argument);
  // A stated uncertainty above the limit is refused as fit_contact refuses it.
  ContactFitOptions options;
  options.max_contact_sigma_m = 1e-5;
  EXPECT_EQ(fit_at_contact(c, s, 10.3e-3, 2e-5, options).status, ContactFitStatus::kTooNoisy);
}

}  // namespace
}  // namespace palp::core

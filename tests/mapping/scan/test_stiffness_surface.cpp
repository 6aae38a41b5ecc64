// A scan's numbers read again at the surface through its fitted contacts
// (stiffness_surface.hpp), on curves made by the indentation law: where it holds, where it does
// not, and what each sample keeps.
#include "palp/mapping/scan/maps/stiffness_surface.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "median.hpp"
#include "palp/core/contact_fit.hpp"
#include "palp/core/indentation.hpp"
#include "palp/core/notation.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using ::palp::testing::median;

struct Synthetic {
  std::vector<storage::SampleRecord> samples;
  std::map<std::int64_t, std::vector<storage::CurveReadingRecord>> curves;
  CurveOf curve_of() const {
    return [this](const storage::SampleRecord& s) { return curves.at(s.id); };
  }
};

// A 9 x 5 raster 1 mm apart over a surface z(x, y) (stage Z, mm) of modulus e_kpa, each curve a
// stroke from 0.4 mm above to 0.8 mm past it in 100 readings with Gaussian noise of noise_n, its
// contact fitted as the probe cycle fits it.
template <typename Z>
Synthetic synthetic(const ScanConfig& config, const Z& z, double e_kpa, double noise_n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_n);
  const core::IndentedSample indented = config.indented_sample();
  Synthetic out;
  std::int64_t id = 1;
  for (int iy = 0; iy < 5; ++iy) {
    for (int ix = 0; ix < 9; ++ix, ++id) {
      storage::SampleRecord s;
      s.id = id;
      s.ix = ix;
      s.iy = iy;
      s.x_mm = 10.0 + ix;
      s.y_mm = 10.0 + iy;
      const double zc = z(s.x_mm, s.y_mm);
      std::vector<core::CurvePoint> points;
      auto& curve = out.curves[id];
      for (int k = 0; k < 100; ++k) {
        const double stage_z = zc - 0.4 + 1.2 * k / 99.0;
        const double f =
            0.01 + core::indentation_force_n(indented, e_kpa * 1e3, core::mm_to_m(stage_z - zc)) + noise(rng);
        curve.push_back({0.01 * k, stage_z, {0.0, 0.0, 0.0}, f});
        points.push_back({core::mm_to_m(stage_z), f});
      }
      const core::ContactFit fit = core::fit_contact(points, indented);
      s.contact_method = "fit";
      s.contact_z_mm = core::m_to_mm(fit.z_contact_m);
      s.contact_sigma_mm = core::m_to_mm(fit.contact_sigma_m);
      s.modulus_kpa = fit.modulus_pa * 1e-3;
      s.flags = fit.fitted() ? 0u : storage::sample_flags::kTooNoisy;
      out.samples.push_back(s);
    }
  }
  return out;
}

ScanConfig uniform_config() {
  return parse_scan_config(testing::read_fixture("uniform_phantom.toml"), "test");
}

const auto level = [](double, double) { return 12.0; };

// Soft silicone's noisy contacts: each alone about 0.02 mm off, the surface through them far less,
// and the numbers read at it as true as the curves allow.
TEST(StiffnessSurface, ReadsEveryPointAtTheSurfaceItsContactsLieOn) {
  const ScanConfig config = uniform_config();
  const Synthetic s = synthetic(config, level, 30.0, 0.003, 4);
  const StiffnessSurface surface = read_at_surface(config, s.samples, s.curve_of());
  ASSERT_TRUE(surface.held) << surface.reason;
  EXPECT_EQ(surface.degree, 1);
  EXPECT_EQ(surface.read, static_cast<int>(surface.updated.size()));
  EXPECT_GE(surface.read, 40);
  double own = 0.0, at = 0.0;
  std::vector<double> e;
  const core::IndentedSample indented = config.indented_sample();
  const double true_force = core::indentation_force_n(indented, 30e3, 0.5e-3);
  std::vector<double> k;
  for (const storage::SampleRecord& u : surface.updated) {
    own += std::pow(u.contact_z_mm - 12.0, 2);
    at += std::pow(u.surface_z_mm - 12.0, 2);
    EXPECT_GT(u.surface_sigma_mm, 0.0);
    e.push_back(u.modulus_kpa / 30.0);
    k.push_back(u.normal_force_n / true_force);
    EXPECT_DOUBLE_EQ(u.stiffness_n_per_mm, u.normal_force_n / config.probe.depth_mm);
  }
  own = std::sqrt(own / surface.read);
  at = std::sqrt(at / surface.read);
  EXPECT_GT(own, 3.0 * at) << "the curves alone place their contacts this well";
  EXPECT_LT(at, 0.01);
  EXPECT_NEAR(median(e), 1.0, 0.02);
  EXPECT_NEAR(median(k), 1.0, 0.02);
  EXPECT_NE(describe(surface).find("degree 1"), std::string::npos) << describe(surface);
}

// A step of 0.3 mm across the middle is no polynomial: the contacts scatter about any smooth
// surface by far more than they are uncertain, and each point keeps its own contact.
TEST(StiffnessSurface, ASampleThatIsNotOneSmoothSheetKeepsEachCurvesOwnContact) {
  const ScanConfig config = uniform_config();
  const Synthetic s = synthetic(
      config, [](double x, double) { return x < 14.0 ? 12.0 : 12.3; }, 200.0, 0.004, 2);
  const StiffnessSurface surface = read_at_surface(config, s.samples, s.curve_of());
  EXPECT_FALSE(surface.held);
  EXPECT_TRUE(surface.updated.empty());
  EXPECT_NE(surface.reason.find("not one smooth surface"), std::string::npos) << surface.reason;
  EXPECT_NE(describe(surface).find("its own fitted contact"), std::string::npos) << describe(surface);
}

TEST(StiffnessSurface, ThresholdScansContinuousScansAndTooFewContactsAreNotRead) {
  ScanConfig config = uniform_config();
  const Synthetic s = synthetic(config, level, 90.0, 0.004, 1);
  ScanConfig threshold = config;
  threshold.probe.method = ProbeMethod::kThreshold;
  EXPECT_FALSE(read_at_surface(threshold, s.samples, s.curve_of()).held);
  ScanConfig continuous = config;
  continuous.scan.strategy = Strategy::kContinuous;
  EXPECT_FALSE(read_at_surface(continuous, s.samples, s.curve_of()).held);
  std::vector<storage::SampleRecord> few(s.samples.begin(), s.samples.begin() + kMinSurfaceContacts - 1);
  const StiffnessSurface none = read_at_surface(config, few, s.curve_of());
  EXPECT_FALSE(none.held);
  EXPECT_NE(none.reason.find("fewer than"), std::string::npos) << none.reason;
  EXPECT_EQ(contact_kind(s.samples), "fit");
  std::vector<storage::SampleRecord> read = s.samples;
  read[3].surface_z_mm = 12.0;
  EXPECT_EQ(contact_kind(read), "surface");
  for (auto& r : read) r.contact_method = "threshold", r.surface_z_mm = storage::kMissing;
  EXPECT_EQ(contact_kind(read), "threshold");
}

// Flagged samples are neither fitted through nor read; a curve that stops short of the depth
// below the surface keeps its own numbers.
TEST(StiffnessSurface, FlaggedSamplesAndShortCurvesKeepWhatTheyHave) {
  const ScanConfig config = uniform_config();
  Synthetic s = synthetic(config, level, 90.0, 0.004, 3);
  s.samples[0].flags = storage::sample_flags::kSafetyLimit;
  auto& short_curve = s.curves.at(s.samples[1].id);
  short_curve.resize(50);  // ends 0.2 mm past the surface
  const StiffnessSurface surface = read_at_surface(config, s.samples, s.curve_of());
  ASSERT_TRUE(surface.held) << surface.reason;
  for (const storage::SampleRecord& u : surface.updated) {
    EXPECT_NE(u.id, s.samples[0].id);
    EXPECT_NE(u.id, s.samples[1].id);
  }
  EXPECT_GE(surface.unread, 1);
}

// Points much harder than the scan's median (a cover over an inclusion, whose contacts lie deep)
// are read at the surface but do not shape it.
TEST(StiffnessSurface, ContactsOverHarderSpotsAreReadButDoNotShapeTheSurface) {
  const ScanConfig config = uniform_config();
  Synthetic s = synthetic(config, level, 90.0, 0.003, 6);
  int harder = 0;
  for (storage::SampleRecord& r : s.samples) {
    if (r.flags != 0 || r.ix < 3 || r.ix > 5 || r.iy < 1 || r.iy > 3) continue;
    r.modulus_kpa *= 5.0;
    r.contact_z_mm += 0.1;
    ++harder;
  }
  ASSERT_EQ(harder, 9);
  const StiffnessSurface surface = read_at_surface(config, s.samples, s.curve_of());
  ASSERT_TRUE(surface.held) << surface.reason;
  EXPECT_EQ(surface.inclusion_contacts, harder);
  EXPECT_EQ(surface.contacts, static_cast<int>(s.samples.size()) - harder);
  EXPECT_EQ(surface.read, static_cast<int>(s.samples.size()));
  for (const storage::SampleRecord& u : surface.updated) EXPECT_NEAR(u.surface_z_mm, 12.0, 0.005);
  EXPECT_NE(describe(surface).find("9 over harder spots"), std::string::npos) << describe(surface);
}

}  // namespace
}  // namespace palp::scan

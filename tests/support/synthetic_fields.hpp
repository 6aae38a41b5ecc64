#pragma once
// Synthetic stiffness fields for the map tests and benchmarks: a background with a smooth random
// texture (hand-mixed silicone) and white sensor noise, plus Gaussian bumps (inclusions).

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "palp/mapping/field/scalar_field.hpp"

namespace palp::field::testing {

struct Bump {
  double x_mm, y_mm, amplitude_n_per_mm, sigma_mm;
};

struct FieldRecipe {
  FieldGeometry grid{81, 26, 0.0, 0.0, 1.0};
  double background_n_per_mm = 0.2;
  double texture_fraction = 0.03;  // RMS of the smooth random field, relative to the background
  double noise_fraction = 0.01;    // RMS of the white sensor noise, relative to the background
  std::vector<Bump> bumps;
  unsigned seed = 1;
};

inline ScalarField make_field(const FieldRecipe& r) {
  std::mt19937 rng(r.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  // Texture: 24 plane waves of 4-15 mm wavelength, scaled to the requested RMS.
  struct Wave {
    double kx, ky, phase;
  };
  std::vector<Wave> waves;
  for (int i = 0; i < 24; ++i) {
    const double wavelength = 4.0 + 11.0 * uni(rng);
    const double angle = 2.0 * std::numbers::pi * uni(rng);
    const double k = 2.0 * std::numbers::pi / wavelength;
    waves.push_back({k * std::cos(angle), k * std::sin(angle), 2.0 * std::numbers::pi * uni(rng)});
  }
  const double wave_scale = r.texture_fraction * r.background_n_per_mm * std::sqrt(2.0 / waves.size());
  ScalarField f(r.grid);
  for (int iy = 0; iy < r.grid.ny; ++iy) {
    for (int ix = 0; ix < r.grid.nx; ++ix) {
      const double x = r.grid.x_mm(ix), y = r.grid.y_mm(iy);
      double v = r.background_n_per_mm;
      for (const Wave& w : waves) v += wave_scale * std::cos(w.kx * x + w.ky * y + w.phase);
      v += r.noise_fraction * r.background_n_per_mm * normal(rng);
      for (const Bump& b : r.bumps) {
        const double d2 = (x - b.x_mm) * (x - b.x_mm) + (y - b.y_mm) * (y - b.y_mm);
        v += b.amplitude_n_per_mm * std::exp(-d2 / (2.0 * b.sigma_mm * b.sigma_mm));
      }
      f.at(ix, iy) = v;
    }
  }
  return f;
}

// Three inclusions of increasing size, several times stiffer than the background, like the
// paper's strip of balls.
inline FieldRecipe three_bumps(unsigned seed = 1) {
  FieldRecipe r;
  r.seed = seed;
  r.bumps = {{15.3, 12.4, 0.6, 1.6}, {39.7, 11.8, 0.6, 2.4}, {63.2, 13.1, 0.6, 3.2}};
  return r;
}

}  // namespace palp::field::testing

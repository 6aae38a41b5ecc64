#pragma once
// Deterministic pseudo-random numbers for the simulator, identical on every platform
// (std::normal_distribution is implementation-defined, so it is not used).

#include <cmath>
#include <cstdint>
#include <numbers>

namespace palp::devices::sim::detail {

// SplitMix64 (Steele, Lea, Flood 2014): a good 64-bit mix, also usable as a counter hash.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from 53 bits.
inline double to_unit(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }

// Hash of (seed, a, b) to a uniform in [0, 1): noise that depends on an index, not on how
// often it is drawn.
inline double hashed_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  return to_unit(splitmix64(splitmix64(splitmix64(seed) ^ a) ^ (b * 0xD1B54A32D192ED03ull)));
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() { return splitmix64(state_++ * 0x9E3779B97F4A7C15ull + 1); }
  double uniform() { return to_unit(next()); }
  double normal() {                     // Box-Muller
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t state_;
};

}  // namespace palp::devices::sim::detail

#pragma once
// A small generated phantom the simulator turns (simulator.phantom.yaw_deg) and curves
// (simulator.phantom.surface): a 40 x 30 x 15 mm block of 90 kPa with two paper balls, tops
// 0.5 mm deep, its corner placed so that its centre comes under the tip (at about (95, 40) mm
// in S with theta 60 deg) with the stage at its mid travel, MPos (50, 25), whatever the yaw.
// Small enough for a dome or a cylinder of a few tens of mm, and for the stage's 50 mm of y
// travel at any turn.

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "palp/core/notation.hpp"

namespace palp::testing {

struct ShapedBall {
  double x_mm, y_mm, diameter_mm;  // centre in the sample's frame K
};
inline const std::vector<ShapedBall> kShapedBalls{{12.0, 15.0, 6.34}, {27.0, 15.0, 9.51}};
inline constexpr double kShapedSizeXMm = 40.0;
inline constexpr double kShapedSizeYMm = 30.0;

struct ShapedSample {
  double yaw_deg = 0.0;
  const char* surface = "plane";  // "plane", "cylinder", "dome"
  double radius_mm = 60.0;
};

// The block's centre from its corner, turned by the yaw (mm, along S's axes).
inline std::array<double, 2> shaped_centre_turned_mm(double yaw_deg) {
  const double a = core::deg_to_rad(yaw_deg);
  const double hx = kShapedSizeXMm / 2, hy = kShapedSizeYMm / 2;
  return {std::cos(a) * hx - std::sin(a) * hy, std::sin(a) * hx + std::cos(a) * hy};
}

// The [simulator.phantom] table (with its field and balls) of the sample.
inline std::string shaped_phantom_toml(const ShapedSample& s) {
  const auto c = shaped_centre_turned_mm(s.yaw_deg);
  std::string t = fmt::format(
      "[simulator.phantom]\norigin_mm = [{}, {}, 0]\nsize_mm = [{}, {}]\nthickness_mm = 15\n"
      "youngs_modulus_kpa = 90\npoisson_ratio = 0.5\nyaw_deg = {}\nsurface = \"{}\"\nsurface_radius_mm = {}\n"
      "\n[simulator.phantom.modulus_field]\nrelative_std = 0.03\ncorrelation_mm = 3\n",
      45.0 - c[0], 15.0 - c[1], kShapedSizeXMm, kShapedSizeYMm, s.yaw_deg, s.surface, s.radius_mm);
  for (const ShapedBall& b : kShapedBalls) {
    t += fmt::format(
        "\n[[simulator.phantom.inclusions]]\nx_mm = {}\ny_mm = {}\ndiameter_mm = {}\ndepth_mm = 0.5\n",
        b.x_mm, b.y_mm, b.diameter_mm);
  }
  return t + "\n";
}

// A fixture's text with its phantom (from [simulator.phantom] to [simulator.noise]) replaced
// by the shaped sample's. Throws when the text has not both tables, so that a fixture edited
// out from under a test fails loudly.
inline std::string with_shaped_phantom(const std::string& text, const ShapedSample& s) {
  const auto from = text.find("[simulator.phantom]");
  const auto to = text.find("[simulator.noise]");
  if (from == std::string::npos || to == std::string::npos || to < from)
    throw std::runtime_error("with_shaped_phantom: no [simulator.phantom] before [simulator.noise]");
  return text.substr(0, from) + shaped_phantom_toml(s) + text.substr(to);
}

}  // namespace palp::testing

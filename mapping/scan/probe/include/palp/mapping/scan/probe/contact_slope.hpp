#pragma once
// The surface's local normal where the next stroke goes, from the contacts already fitted
// around it: a least-squares plane z(x, y) through the nearest of them, in the stage frame S.
//
// A vertical stroke on a slope slides down it, and the friction reads as normal force through
// a frictionless prior: on a sample tilted by 5 degrees the modulus came out 5 % low and the
// contact 0.04 mm high (200 kPa, 10 seeds). Where this gives a normal, the probe strokes along it
// and senses along it (Eq. (21) without its friction term): 0.976 and 0.023 mm RMS, most of that
// the scan's first strokes, still vertical. Adding the friction's direction to the prior of a
// vertical stroke instead was measured worse: the load cells resolve it poorly, and a third of
// the curves came out too noisy to fit.
//
// One neighbour's contact is uncertain by about 0.02 mm, 1.2 degrees over 1 mm, so the plane
// takes up to kNeighbours of them and is used only when they spread at least kMinSpreadMm in every
// direction; spread along one direction only (a raster's first row) they give the slope along
// it and level across. Either is used only when the slope stands out of the contacts' scatter
// (a level sample keeps its vertical strokes).

#include <optional>
#include <vector>

#include "palp/core/types.hpp"

namespace palp::scan {

class ContactSlope {
 public:
  static constexpr int kNeighbours = 12;
  // Fewer will do at a scan's start (a line of 5 over 4 mm fixes its slope to a degree on
  // 200 kPa); the significance test below keeps their noise out.
  static constexpr int kMinNeighbours = 5;
  static constexpr double kMinSpreadMm = 0.5;  // RMS distance from their centroid, each axis
  // Only contacts this close count: a raster's and a refinement's 1 mm neighbours. A surface
  // registration's lattice (10 mm) strokes vertically throughout, all its contacts alike:
  // its first few stroked vertically and the rest along a normal mixes two biases on a slope
  // (on 8 degrees the fitted surface's gradient came out 0.005 off).
  static constexpr double kRadiusMm = 3.0;
  // A level sample stays level: the slope counts only this many standard deviations from zero
  // (on 30 kPa the contacts scatter 0.06 mm, a plane through 12 of them tilts ~0.8 degrees at
  // random, and sensing along it moves the stiffness by 1 %). With the scatter estimated from
  // the plane's 9 degrees of freedom, 4 is F(2, 9)'s 1 % point (8.0 = 4^2 / 2); a 5 degree tilt
  // stands 25 deviations out on 200 kPa, 5 on 30 kPa.
  static constexpr double kSignificance = 4.0;
  // Beyond this slope (mm per mm) the plane is not one surface but a step or an edge.
  static constexpr double kMaxSlope = 0.5;

  // A fitted contact at stage (x_mm, y_mm), stage Z z_mm.
  void add(double x_mm, double y_mm, double z_mm);
  [[nodiscard]] std::size_t size() const { return points_.size(); }

  // The unit normal in S towards the tip, normalise(-dz/dx, -dz/dy, 1) (as
  // field::FittedSurface::normal_S), at stage (x_mm, y_mm); empty when the neighbours do not
  // span a plane.
  [[nodiscard]] std::optional<core::Vector3> normal_S(double x_mm, double y_mm) const;

 private:
  std::vector<core::Vector3> points_;  // mm
};

}  // namespace palp::scan

#pragma once
// The surface's local normal where the next stroke goes, from the contacts already fitted
// around it: a least-squares plane z(x, y) through the nearest of them, in the stage frame S.
//
// The probe's prior is the contact force's direction (Eq. (21) without its friction term). The
// configured normal is the level sample's; on a sample tilted by 5 degrees a prior along it reads
// the modulus 5 % low, along the neighbours' plane 3 % low (200 kPa, 10 seeds: 0.949 -> 0.970,
// the stiffness 0.970 -> 0.989). Adding the friction of the vertical stroke against the slope to
// the prior (force in the plane of the normal and the stroke's tangent) was measured worse: the
// load cells resolve that tangent poorly, and a third of the curves came out too noisy to fit.
//
// One neighbour's contact is uncertain by about 0.02 mm, 1.2 degrees over 1 mm, so the plane
// takes kNeighbours of them and is used only when they spread at least kMinSpreadMm in every
// direction (the first row of a raster is one line: the configured normal until the next),
// and only when the slope stands out of the contacts' scatter.

#include <optional>
#include <vector>

#include "palp/core/types.hpp"

namespace palp::scan {

class ContactSlope {
 public:
  static constexpr int kNeighbours = 12;
  static constexpr double kMinSpreadMm = 0.5;  // RMS distance from their centroid, each axis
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
  void clear() { points_.clear(); }
  [[nodiscard]] std::size_t size() const { return points_.size(); }

  // The unit normal in S towards the tip, normalise(-dz/dx, -dz/dy, 1) (as
  // field::FittedSurface::normal_S), at stage (x_mm, y_mm); empty when the neighbours do not
  // span a plane.
  [[nodiscard]] std::optional<core::Vector3> normal_S(double x_mm, double y_mm) const;

 private:
  std::vector<core::Vector3> points_;  // mm
};

}  // namespace palp::scan

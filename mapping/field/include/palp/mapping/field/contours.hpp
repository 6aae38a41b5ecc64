#pragma once
// Iso-lines of a sampled field by marching squares: one straight segment per crossed cell
// (two for a saddle cell, resolved by the cell-centre mean), end points linearly interpolated on
// the cell edges, in the field's coordinates (mm).

#include <vector>

#include "palp/mapping/field/scalar_field.hpp"

namespace palp::field {

struct Segment {
  double x0_mm, y0_mm, x1_mm, y1_mm;
};

// Appends the segments of the level set field == level to out (a sample equal to the level counts
// as above it).
void iso_segments(const ScalarField& field, double level, std::vector<Segment>& out);
[[nodiscard]] std::vector<Segment> iso_segments(const ScalarField& field, double level);

}  // namespace palp::field

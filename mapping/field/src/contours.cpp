#include "palp/mapping/field/contours.hpp"

namespace palp::field {

void iso_segments(const ScalarField& field, double level, std::vector<Segment>& out) {
  const FieldGeometry& g = field.geometry;
  const double h = g.step_mm;
  for (int iy = 0; iy + 1 < g.ny; ++iy) {
    const double* lo = field.row(iy);
    const double* hi = field.row(iy + 1);
    const double y = g.y_mm(iy);
    for (int ix = 0; ix + 1 < g.nx; ++ix) {
      const double v00 = lo[ix], v10 = lo[ix + 1], v01 = hi[ix], v11 = hi[ix + 1];
      const int code =
          (v00 >= level ? 1 : 0) | (v10 >= level ? 2 : 0) | (v11 >= level ? 4 : 0) | (v01 >= level ? 8 : 0);
      if (code == 0 || code == 15) continue;
      const double x = g.x_mm(ix);
      // Crossing points on the four cell edges (only the ones used are meaningful).
      auto bottom = [&] { return std::pair{x + h * (level - v00) / (v10 - v00), y}; };
      auto top = [&] { return std::pair{x + h * (level - v01) / (v11 - v01), y + h}; };
      auto left = [&] { return std::pair{x, y + h * (level - v00) / (v01 - v00)}; };
      auto right = [&] { return std::pair{x + h, y + h * (level - v10) / (v11 - v10)}; };
      auto emit = [&](std::pair<double, double> a, std::pair<double, double> b) {
        out.push_back({a.first, a.second, b.first, b.second});
      };
      switch (code) {
        case 1:
        case 14: emit(left(), bottom()); break;
        case 2:
        case 13: emit(bottom(), right()); break;
        case 3:
        case 12: emit(left(), right()); break;
        case 4:
        case 11: emit(right(), top()); break;
        case 6:
        case 9: emit(bottom(), top()); break;
        case 7:
        case 8: emit(left(), top()); break;
        case 5: {  // v00 and v11 above
          if (0.25 * (v00 + v10 + v01 + v11) >= level) {
            emit(bottom(), right());
            emit(left(), top());
          } else {
            emit(left(), bottom());
            emit(right(), top());
          }
          break;
        }
        case 10: {  // v10 and v01 above
          if (0.25 * (v00 + v10 + v01 + v11) >= level) {
            emit(left(), bottom());
            emit(right(), top());
          } else {
            emit(bottom(), right());
            emit(left(), top());
          }
          break;
        }
        default: break;
      }
    }
  }
}

std::vector<Segment> iso_segments(const ScalarField& field, double level) {
  std::vector<Segment> out;
  iso_segments(field, level, out);
  return out;
}

}  // namespace palp::field

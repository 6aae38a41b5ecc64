#pragma once
// A scalar field sampled on a regular, axis-aligned grid in the stage's XY plane: the common
// currency between the stiffness grid, the spline, the peak finder, the renderer and the exports.

#include <cstddef>
#include <vector>

namespace palp::field {

// Sample (ix, iy) sits at (x0_mm + ix * step_mm, y0_mm + iy * step_mm).
struct FieldGeometry {
  int nx = 0;
  int ny = 0;
  double x0_mm = 0.0;
  double y0_mm = 0.0;
  double step_mm = 1.0;

  [[nodiscard]] double x_mm(int ix) const { return x0_mm + ix * step_mm; }
  [[nodiscard]] double y_mm(int iy) const { return y0_mm + iy * step_mm; }
  [[nodiscard]] double width_mm() const { return (nx - 1) * step_mm; }
  [[nodiscard]] double height_mm() const { return (ny - 1) * step_mm; }
  [[nodiscard]] std::size_t size() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  }
  [[nodiscard]] bool contains(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx && iy < ny; }

  // Throws std::invalid_argument unless nx, ny >= 1 and step_mm is finite and > 0.
  void validate() const;
};

// Row-major with rows along y: values[iy * nx + ix]. Units are the caller's (N/mm for maps).
struct ScalarField {
  FieldGeometry geometry;
  std::vector<double> values;

  ScalarField() = default;
  explicit ScalarField(const FieldGeometry& g, double fill = 0.0);

  [[nodiscard]] double& at(int ix, int iy) { return values[index(ix, iy)]; }
  [[nodiscard]] double at(int ix, int iy) const { return values[index(ix, iy)]; }
  [[nodiscard]] std::size_t index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(geometry.nx) +
           static_cast<std::size_t>(ix);
  }
  [[nodiscard]] const double* row(int iy) const { return values.data() + index(0, iy); }
  [[nodiscard]] double* row(int iy) { return values.data() + index(0, iy); }
};

}  // namespace palp::field

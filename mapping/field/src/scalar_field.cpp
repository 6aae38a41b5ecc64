#include "palp/mapping/field/scalar_field.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace palp::field {

void FieldGeometry::validate() const {
  if (nx < 1 || ny < 1) {
    throw std::invalid_argument("field size must be at least 1 x 1, got " + std::to_string(nx) + " x " +
                                std::to_string(ny));
  }
  if (!std::isfinite(step_mm) || step_mm <= 0.0) {
    throw std::invalid_argument("field step_mm must be finite and > 0, got " + std::to_string(step_mm));
  }
  if (!std::isfinite(x0_mm) || !std::isfinite(y0_mm)) {
    throw std::invalid_argument("field origin must be finite");
  }
}

ScalarField::ScalarField(const FieldGeometry& g, double fill) : geometry(g) {
  geometry.validate();
  values.assign(geometry.size(), fill);
}

}  // namespace palp::field

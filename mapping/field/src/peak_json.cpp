#include "palp/mapping/field/peak_json.hpp"

namespace palp::field {

void to_json(nlohmann::json& j, const Peak& peak) {
  j = {{"x_mm", peak.x_mm},
       {"y_mm", peak.y_mm},
       {"stiffness_n_per_mm", peak.stiffness_n_per_mm},
       {"prominence_n_per_mm", peak.prominence_n_per_mm},
       {"area_mm2", peak.area_mm2},
       {"diameter_mm", peak.diameter_mm}};
}

}  // namespace palp::field

#pragma once
// A peak as JSON, as every command prints it (`show` adds the rank, `compare` leaves out
// the area):
//   {"x_mm", "y_mm", "stiffness_n_per_mm", "prominence_n_per_mm", "area_mm2", "diameter_mm"}
// Found by nlohmann's argument-dependent lookup, so that `nlohmann::json j = peaks;` turns a
// std::vector<Peak> into an array (strongest first, as find_peaks orders them).

#include <nlohmann/json.hpp>

#include "palp/mapping/field/peaks.hpp"

namespace palp::field {

void to_json(nlohmann::json& j, const Peak& peak);

}  // namespace palp::field

#include "palp/devices/load_cells.hpp"

#include "palp/core/notation.hpp"

namespace palp::devices {

core::Vector3 LoadCellAverage::mean_n() const { return mean_g * core::kNewtonsPerGramForce; }
core::Vector3 LoadCellAverage::std_n() const { return std_g * core::kNewtonsPerGramForce; }
core::Vector3 StampedLoadCellReading::tau_n() const { return tau_g * core::kNewtonsPerGramForce; }

}  // namespace palp::devices

#pragma once
// The scatter plot of a validation, like the paper's Fig. 13: every applied (actual) and
// sensed tip force in the XY-plane of the base frame, in grams-force, one colour per
// configuration (actual: open circles, sensed: crosses), with the summary error.

#include <filesystem>
#include <string>
#include <vector>

#include "palp/mapping/procedures/validation.hpp"

namespace palp::procedures {

// PNG bytes of the plot. Throws std::invalid_argument for no rows.
std::string render_validation_plot(const std::vector<ValidationRow>& rows, const ValidationSummary& summary,
                                   const std::string& title);

// Written whole (a temporary name in the same folder, then renamed). Throws
// std::runtime_error "cannot write validation plot <path>: <reason>".
void write_validation_plot(const std::filesystem::path& path, const std::vector<ValidationRow>& rows,
                           const ValidationSummary& summary, const std::string& title);

}  // namespace palp::procedures

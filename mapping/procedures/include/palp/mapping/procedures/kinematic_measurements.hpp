#pragma once
// Measured angles for the kinematic calibration from a CSV file (a camera's or a tracker's
// measurements of poses commanded by the nominal model, Eq. (1)):
//
//   desired_deg,measured_deg,delta_deg
//   90,90.1,0
//   80,82.4,0
//
// A header row names the columns, in any order: desired_deg and measured_deg are required,
// delta_deg is optional (0 when absent). Blank lines and lines starting with '#' are skipped.
// Parsing is strict: a missing or unknown column, a cell that is not a finite number, or a
// row with too few or too many cells throws core::ConfigError keyed "<source>:<line>".

#include <filesystem>
#include <string>
#include <vector>

#include "palp/mapping/procedures/kinematic_calibration.hpp"

namespace palp::procedures {

std::vector<KinematicPoint> parse_kinematic_measurements(const std::string& text, const std::string& source);
// Reads the file; an unreadable file throws ConfigError(path, reason).
std::vector<KinematicPoint> load_kinematic_measurements(const std::filesystem::path& path);

}  // namespace palp::procedures

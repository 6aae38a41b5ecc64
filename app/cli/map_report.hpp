#pragma once
// The stiffness map of a scan as `palpate map` and `palpate scan` print it.

#include <iosfwd>

#include "palp/mapping/scan/maps/scan_map.hpp"

namespace palp::cli {

// Human-readable: the image path and one line per peak.
void print_map_report(const scan::MapReport& report, std::ostream& out);

}  // namespace palp::cli

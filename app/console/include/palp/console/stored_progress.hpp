#pragma once
// The progress of a running scan as its rows in the database tell it, for the scans the console
// does not run itself (another `palpate scan`, on this computer or another rig's): the console
// hears nothing of those but what they store, so it counts their rows.

#include <cstdint>

#include <nlohmann/json.hpp>

#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::console {

// {"done", "planned", "unit", "readings"} as the live `progress` message counts: "points"
// (samples stored of planned_points) for a raster or adaptive scan; "lines" for a continuous
// one (lines stored, of the lines along the axis of its first line; `planned` null until a
// line is stored, as the axis is chosen once the surface is registered), with its readings.
// `samples` and `readings` are the scan's counts as the listing read them.
nlohmann::json stored_progress(storage::Repository& repo, const storage::ScanRecord& scan,
                               std::int64_t samples, std::int64_t readings);

}  // namespace palp::console

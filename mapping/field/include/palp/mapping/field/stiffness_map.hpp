#pragma once
// From a scan's grid records to the map and its files in two calls, so that commands stay thin:
//   auto map = build_stiffness_map(StiffnessGrid::from_records(geometry, records), options);
//   auto files = write_map_files(map, "scan_7.png", heatmap_options);
// and `nlohmann::json j = map.peaks;` for --json output (peak_json.hpp).

#include <filesystem>
#include <vector>

#include "palp/mapping/field/heatmap.hpp"
#include "palp/mapping/field/peak_json.hpp"
#include "palp/mapping/field/peaks.hpp"
#include "palp/mapping/field/scalar_field.hpp"
#include "palp/mapping/field/stiffness_grid.hpp"

namespace palp::field {

struct MapOptions {
  double resolution_mm = 0.1;  // spline evaluation step
  PeakOptions peaks;
};

struct StiffnessMap {
  StiffnessGrid grid;       // measured values and mask, masked points filled
  ScalarField field;        // bicubic spline of grid.filled() every resolution_mm
  Background background;    // of field
  std::vector<Peak> peaks;  // of field, strongest first
};

// Throws std::invalid_argument (bad resolution) or palp::core::ConfigError (bad peak options).
[[nodiscard]] StiffnessMap build_stiffness_map(StiffnessGrid grid, const MapOptions& options = {});

// Heatmap layers for this map: its peaks and masked points.
[[nodiscard]] HeatmapOverlay overlay_of(const StiffnessMap& map);

// options, with iso-lines only above the map's background threshold unless options set a
// contour_min (iso-lines through the noisy background would only draw its texture).
[[nodiscard]] HeatmapOptions heatmap_options_for(const StiffnessMap& map, HeatmapOptions options);

struct MapFiles {
  std::filesystem::path image;      // <stem>.png
  std::filesystem::path field_csv;  // <stem>_map.csv     (interpolated field, wide)
  std::filesystem::path grid_csv;   // <stem>_grid.csv    (measurement grid with states, long)
  std::filesystem::path field_raw;  // <stem>_map.f32     (float32) + <stem>_map.f32.json
  std::filesystem::path field_raw_header;
};

// File names derived from the image path (its extension replaced).
[[nodiscard]] MapFiles map_file_names(const std::filesystem::path& image);

// Renders (with heatmap_options_for) and writes the image and the three data files; returns their paths. Throws
// std::runtime_error naming a file that cannot be written.
MapFiles write_map_files(const StiffnessMap& map, const std::filesystem::path& image,
                         const HeatmapOptions& options);

}  // namespace palp::field

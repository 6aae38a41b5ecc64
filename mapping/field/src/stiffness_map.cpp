#include "palp/mapping/field/stiffness_map.hpp"

#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/grid_export.hpp"

namespace palp::field {

StiffnessMap build_stiffness_map(StiffnessGrid grid, const MapOptions& options) {
  options.peaks.validate();
  ScalarField field = upsample_bicubic(grid.filled(), options.resolution_mm);
  Background background = estimate_background(field, options.peaks.background_k_mad);
  std::vector<Peak> peaks = find_peaks(field, options.peaks);
  return StiffnessMap{std::move(grid), std::move(field), background, std::move(peaks)};
}

HeatmapOverlay overlay_of(const StiffnessMap& map) { return HeatmapOverlay::of(map.grid, map.peaks); }

HeatmapOptions heatmap_options_for(const StiffnessMap& map, HeatmapOptions options) {
  if (!options.contour_min) options.contour_min = map.background.threshold_n_per_mm;
  return options;
}

MapFiles map_file_names(const std::filesystem::path& image) {
  std::filesystem::path stem = image;
  stem.replace_extension();
  auto with = [&](const char* suffix) {
    std::filesystem::path p = stem;
    p += suffix;
    return p;
  };
  MapFiles f;
  f.image = with(".png");
  f.field_csv = with("_map.csv");
  f.grid_csv = with("_grid.csv");
  f.field_raw = with("_map.f32");
  f.field_raw_header = raw_sidecar_path(f.field_raw);
  return f;
}

MapFiles write_map_files(const StiffnessMap& map, const std::filesystem::path& image,
                         const HeatmapOptions& options) {
  const MapFiles files = map_file_names(image);
  write_png(files.image, render_heatmap(map.field, overlay_of(map), heatmap_options_for(map, options)));
  write_field_csv(files.field_csv, map.field);
  write_grid_csv(files.grid_csv, map.grid);
  write_field_raw(files.field_raw, map.field, "N/mm");
  return files;
}

}  // namespace palp::field

#pragma once
// The stiffness map as a figure: the field in a perceptual colormap with y up, mm axes, a
// colorbar in the field's units, iso-lines at the colorbar's ticks, numbered peak markers and the
// masked (flagged or unmeasured) grid points hatched, under a title. Any scalar field renders
// (a GP's posterior standard deviation too: change the colorbar label, turn peaks off).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "palp/mapping/field/opencv.hpp"

#include "palp/mapping/field/colormap.hpp"
#include "palp/mapping/field/peaks.hpp"
#include "palp/mapping/field/scalar_field.hpp"
#include "palp/mapping/field/stiffness_grid.hpp"

namespace palp::field {

struct HeatmapOptions {
  Colormap colormap = Colormap::viridis;
  std::string title;  // see map_title()
  std::string colorbar_label = "stiffness (N/mm)";
  // The coordinates the axes are in, after the x axis' "x (mm), ": e.g. "sample coordinates
  // (registration 3)"; empty: "x (mm)" alone.
  std::string frame_label;
  int map_width_px = 1200;                     // width of the map area; height keeps the aspect
  int max_map_height_px = 800;                 // tall regions are scaled down to fit this
  bool contours = true;                        // iso-lines at the colorbar's tick values
  std::optional<double> contour_min;           // no iso-line below this (e.g. the background)
  std::optional<double> value_min, value_max;  // colour range; default the field's range

  // Throws palp::core::ConfigError naming the key for sizes outside 200..4000 px or an empty or
  // inverted value range.
  void validate() const;
};

// What is drawn over the field.
struct HeatmapOverlay {
  std::vector<Peak> peaks;        // numbered 1, 2, ... in this order
  FieldGeometry grid;             // the measurement grid the masked points refer to
  std::vector<GridPoint> masked;  // hatched cells of grid.step_mm around each point

  // Peaks and masked points of one map.
  static HeatmapOverlay of(const StiffnessGrid& grid, std::vector<Peak> peaks);
};

// "Stiffness map: <sample> - scan <scan id> - <date>", leaving out empty parts.
[[nodiscard]] std::string map_title(const std::string& sample, const std::string& scan_id,
                                    const std::string& date);

// Where things go in the image (pixels), from the field's extent and the options.
struct HeatmapLayout {
  cv::Size image;
  cv::Rect map;       // the field, y up
  cv::Rect colorbar;  // the colour scale, high end at the top
  cv::Rect title;     // the band above the map holding the title
  double px_per_mm_x = 1.0;
  double px_per_mm_y = 1.0;
};
[[nodiscard]] HeatmapLayout heatmap_layout(const FieldGeometry& field, const HeatmapOptions& options);

// BGR 8-bit image of heatmap_layout(field.geometry, options).image size. Throws std::invalid_argument for an empty or non-finite field, or (via
// validate) bad options.
[[nodiscard]] cv::Mat render_heatmap(const ScalarField& field, const HeatmapOverlay& overlay,
                                     const HeatmapOptions& options);

// Writes any image as PNG, whole or not at all (a temporary file beside it, then a rename);
// throws std::runtime_error naming the path if it cannot.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace palp::field

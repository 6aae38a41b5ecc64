#pragma once
// Points marked on a rendered heatmap: where a field's values were measured, over a field made
// from them (a posterior standard deviation, say), so that the figure shows why it looks as it
// does.

#include <span>

#include "palp/mapping/field/heatmap.hpp"

namespace palp::field {

struct PointMark {
  double x_mm = 0.0;
  double y_mm = 0.0;
  bool flagged = false;  // a point probed without a usable value
};

// Draws each mark on `image`, a render_heatmap(field, ..., options) image: a white dot with a
// black rim, or a red cross where flagged, sized from the spacing of the marked points
// (grid_step_mm), in render_heatmap's mm -> pixel mapping.
void draw_point_marks(cv::Mat& image, const FieldGeometry& field, const HeatmapOptions& options,
                      double grid_step_mm, std::span<const PointMark> marks);

}  // namespace palp::field

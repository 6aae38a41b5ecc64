#include "palp/mapping/field/point_marks.hpp"

#include <algorithm>

namespace palp::field {

void draw_point_marks(cv::Mat& image, const FieldGeometry& field, const HeatmapOptions& options,
                      double grid_step_mm, std::span<const PointMark> marks) {
  // The same mm -> pixel mapping as render_heatmap (y up, pixel centres at +0.5).
  const HeatmapLayout layout = heatmap_layout(field, options);
  const double y_top_mm = field.y0_mm + layout.map.height / layout.px_per_mm_y;
  const int radius = std::clamp(static_cast<int>(0.18 * grid_step_mm * layout.px_per_mm_x), 2, 6);
  for (const PointMark& m : marks) {
    const cv::Point c(static_cast<int>(layout.map.x + (m.x_mm - field.x0_mm) * layout.px_per_mm_x),
                      static_cast<int>(layout.map.y + (y_top_mm - m.y_mm) * layout.px_per_mm_y));
    if (!m.flagged) {
      cv::circle(image, c, radius + 1, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
      cv::circle(image, c, radius, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
    } else {
      const cv::Point d(radius + 1, radius + 1), e(radius + 1, -(radius + 1));
      cv::line(image, c - d, c + d, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
      cv::line(image, c - e, c + e, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
    }
  }
}

}  // namespace palp::field

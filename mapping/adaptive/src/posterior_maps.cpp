#include "palp/mapping/adaptive/posterior_maps.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/grid_export.hpp"
#include "palp/mapping/field/point_marks.hpp"
#include "palp/mapping/field/stiffness_grid.hpp"

namespace palp::adaptive {
namespace {

field::ScalarField field_of(const field::FieldGeometry& geometry, const Eigen::MatrixXd& values) {
  field::ScalarField f(geometry);
  for (int iy = 0; iy < geometry.ny; ++iy) {
    for (int ix = 0; ix < geometry.nx; ++ix) f.at(ix, iy) = values(ix, iy);
  }
  return f;
}

}  // namespace

AdaptivePosterior posterior_of(AdaptivePlanner& planner, const field::FieldGeometry& grid,
                               std::span<const ProbeRecord> probes_in_order) {
  if (planner.grid().nx != grid.nx || planner.grid().ny != grid.ny) {
    throw std::invalid_argument("adaptive posterior: the planner's grid is not the region's");
  }
  AdaptivePosterior out;
  out.mean_n_per_mm = field_of(grid, planner.posterior_mean_n_per_mm());
  out.std_n_per_mm = field_of(grid, planner.posterior_std_n_per_mm());
  out.probes.assign(probes_in_order.begin(), probes_in_order.end());
  return out;
}

field::StiffnessMap posterior_mean_map(const AdaptivePosterior& posterior, const field::MapOptions& options) {
  const field::FieldGeometry& g = posterior.mean_n_per_mm.geometry;
  std::vector<field::GridRecord> records;
  records.reserve(g.size());
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) records.push_back({ix, iy, posterior.mean_n_per_mm.at(ix, iy), false});
  }
  return field::build_stiffness_map(field::StiffnessGrid::from_records(g, records), options);
}

field::ScalarField posterior_std_field(const AdaptivePosterior& posterior, double resolution_mm) {
  field::ScalarField f = field::upsample_bicubic(posterior.std_n_per_mm, resolution_mm);
  for (double& v : f.values) v = std::max(v, 0.0);  // the spline may undershoot between knots
  return f;
}

cv::Mat render_posterior_std(const AdaptivePosterior& posterior, double resolution_mm,
                             field::HeatmapOptions options) {
  options.colorbar_label = "posterior std (N/mm)";
  options.contours = false;
  options.contour_min.reset();
  const field::ScalarField field = posterior_std_field(posterior, resolution_mm);
  cv::Mat img = field::render_heatmap(field, field::HeatmapOverlay{}, options);
  const field::FieldGeometry& grid = posterior.std_n_per_mm.geometry;
  std::vector<field::PointMark> marks;
  marks.reserve(posterior.probes.size());
  for (const ProbeRecord& p : posterior.probes) {
    marks.push_back({grid.x_mm(p.ix), grid.y_mm(p.iy), !std::isfinite(p.stiffness_n_per_mm)});
  }
  field::draw_point_marks(img, field.geometry, options, grid.step_mm, marks);
  return img;
}

PosteriorStdFiles write_posterior_std_files(const AdaptivePosterior& posterior,
                                            const std::filesystem::path& image, double resolution_mm,
                                            const field::HeatmapOptions& options) {
  const field::MapFiles names = field::map_file_names(image);
  PosteriorStdFiles files{names.image, names.field_csv, names.field_raw, names.field_raw_header};
  field::write_png(files.image, render_posterior_std(posterior, resolution_mm, options));
  const field::ScalarField field = posterior_std_field(posterior, resolution_mm);
  field::write_field_csv(files.field_csv, field);
  field::write_field_raw(files.field_raw, field, "N/mm");
  return files;
}

}  // namespace palp::adaptive

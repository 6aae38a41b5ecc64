#include "palp/mapping/scan/adaptive_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "palp/mapping/scan/adaptive_sequence.hpp"
#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/grid_export.hpp"

namespace palp::mapping {
namespace {

ScalarField field_of(const FieldGeometry& geometry, const Eigen::MatrixXd& values) {
  ScalarField f(geometry);
  for (int iy = 0; iy < geometry.ny; ++iy) {
    for (int ix = 0; ix < geometry.nx; ++ix) f.at(ix, iy) = values(ix, iy);
  }
  return f;
}

}  // namespace

FieldGeometry region_geometry(const RegionConfig& region) {
  FieldGeometry g;
  g.nx = region.nx();
  g.ny = region.ny();
  g.x0_mm = region.origin_mm[0];
  g.y0_mm = region.origin_mm[1];
  g.step_mm = region.step_mm;
  return g;
}

AdaptivePosterior adaptive_posterior(const ScanConfig& config, std::span<const ProbeRecord> probes_in_order) {
  if (probes_in_order.empty()) throw std::invalid_argument("adaptive posterior: no samples");
  const auto sequence = make_adaptive_sequence(config);
  for (const ProbeRecord& p : probes_in_order) sequence->observe({p.ix, p.iy}, p.stiffness_n_per_mm);
  return posterior_of(sequence->planner(), config.region, probes_in_order);
}

AdaptivePosterior posterior_of(AdaptivePlanner& planner, const RegionConfig& region,
                               std::span<const ProbeRecord> probes_in_order) {
  const FieldGeometry geometry = region_geometry(region);
  if (planner.grid().nx != geometry.nx || planner.grid().ny != geometry.ny) {
    throw std::invalid_argument("adaptive posterior: the planner's grid is not the region's");
  }
  AdaptivePosterior out;
  out.mean_n_per_mm = field_of(geometry, planner.posterior_mean_n_per_mm());
  out.std_n_per_mm = field_of(geometry, planner.posterior_std_n_per_mm());
  out.probes.assign(probes_in_order.begin(), probes_in_order.end());
  return out;
}

StiffnessMap posterior_mean_map(const AdaptivePosterior& posterior, const MapOptions& options) {
  const FieldGeometry& g = posterior.mean_n_per_mm.geometry;
  std::vector<GridRecord> records;
  records.reserve(g.size());
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) records.push_back({ix, iy, posterior.mean_n_per_mm.at(ix, iy), false});
  }
  return build_stiffness_map(StiffnessGrid::from_records(g, records), options);
}

ScalarField posterior_std_field(const AdaptivePosterior& posterior, double resolution_mm) {
  ScalarField f = upsample_bicubic(posterior.std_n_per_mm, resolution_mm);
  for (double& v : f.values) v = std::max(v, 0.0);  // the spline may undershoot between knots
  return f;
}

cv::Mat render_posterior_std(const AdaptivePosterior& posterior, double resolution_mm, HeatmapOptions options) {
  options.colorbar_label = "posterior std (N/mm)";
  options.contours = false;
  options.contour_min.reset();
  const ScalarField field = posterior_std_field(posterior, resolution_mm);
  cv::Mat img = render_heatmap(field, HeatmapOverlay{}, options);
  // The same mm -> pixel mapping as render_heatmap (y up, pixel centres at +0.5).
  const HeatmapLayout layout = heatmap_layout(field.geometry, options);
  const FieldGeometry& g = field.geometry;
  const double y_top_mm = g.y0_mm + layout.map.height / layout.px_per_mm_y;
  const FieldGeometry& grid = posterior.std_n_per_mm.geometry;
  const int radius = std::clamp(static_cast<int>(0.18 * grid.step_mm * layout.px_per_mm_x), 2, 6);
  for (const ProbeRecord& p : posterior.probes) {
    const cv::Point c(static_cast<int>(layout.map.x + (grid.x_mm(p.ix) - g.x0_mm) * layout.px_per_mm_x),
                      static_cast<int>(layout.map.y + (y_top_mm - grid.y_mm(p.iy)) * layout.px_per_mm_y));
    if (std::isfinite(p.stiffness_n_per_mm)) {
      cv::circle(img, c, radius + 1, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
      cv::circle(img, c, radius, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
    } else {
      const cv::Point d(radius + 1, radius + 1), e(radius + 1, -(radius + 1));
      cv::line(img, c - d, c + d, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
      cv::line(img, c - e, c + e, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
    }
  }
  return img;
}

PosteriorStdFiles write_posterior_std_files(const AdaptivePosterior& posterior, const std::filesystem::path& image,
                                            double resolution_mm, const HeatmapOptions& options) {
  const MapFiles names = map_file_names(image);
  PosteriorStdFiles files{names.image, names.field_csv, names.field_raw, names.field_raw_header};
  write_png(files.image, render_posterior_std(posterior, resolution_mm, options));
  const ScalarField field = posterior_std_field(posterior, resolution_mm);
  write_field_csv(files.field_csv, field);
  write_field_raw(files.field_raw, field, "N/mm");
  return files;
}

ScanMaps build_scan_maps(const ScanConfig& config, std::span<const storage::SampleRecord> samples,
                         const MapOptions& options) {
  if (config.scan.strategy == Strategy::kAdaptive) {
    std::vector<ProbeRecord> probes;
    probes.reserve(samples.size());
    for (const auto& s : samples) probes.push_back({s.ix, s.iy, s.stiffness_n_per_mm});
    AdaptivePosterior posterior = adaptive_posterior(config, probes);
    StiffnessMap map = posterior_mean_map(posterior, options);
    return {std::move(map), std::move(posterior)};
  }
  std::vector<GridRecord> records;
  records.reserve(samples.size());
  for (const auto& s : samples) {
    records.push_back({s.ix, s.iy, s.stiffness_n_per_mm, s.flags != 0 || !std::isfinite(s.stiffness_n_per_mm)});
  }
  return {build_stiffness_map(StiffnessGrid::from_records(region_geometry(config.region), records), options),
          std::nullopt};
}

}  // namespace palp::mapping

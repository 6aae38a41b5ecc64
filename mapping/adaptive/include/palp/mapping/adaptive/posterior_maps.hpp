#pragma once
// The maps of an adaptive scan. The adaptive strategy probes only part of the grid, so its map
// is the model's answer rather than the measurements: the Gaussian-process posterior mean on
// the scan's whole grid (every point is model output, so nothing is hatched as missing), upsampled
// and searched for peaks exactly like a raster's map, and a second image of the posterior standard
// deviation with the probed points marked, which shows where the model is sure and why.

#include <filesystem>
#include <span>
#include <vector>

#include "palp/mapping/adaptive/adaptive_planner.hpp"
#include "palp/mapping/field/heatmap.hpp"
#include "palp/mapping/field/scalar_field.hpp"
#include "palp/mapping/field/stiffness_map.hpp"

namespace palp::adaptive {

// One probe result, as the scan fed it to the strategy (a non-finite stiffness is a flagged
// point without a value).
struct ProbeRecord {
  int ix = 0;
  int iy = 0;
  double stiffness_n_per_mm = 0.0;
};

struct AdaptivePosterior {
  field::ScalarField mean_n_per_mm;  // on the scan grid (region origin and step)
  field::ScalarField std_n_per_mm;   // of the latent field, >= 0
  std::vector<ProbeRecord> probes;   // in probe order
};

// The posterior of a planner that has seen exactly `probes_in_order`, on `grid` (the scan's
// grid: the planner's nx x ny at the region's origin and step). Throws std::invalid_argument
// when the planner's grid is not nx x ny.
[[nodiscard]] AdaptivePosterior posterior_of(AdaptivePlanner& planner, const field::FieldGeometry& grid,
                                             std::span<const ProbeRecord> probes_in_order);

// The posterior mean as a complete grid, upsampled at options.resolution_mm, with its peaks.
[[nodiscard]] field::StiffnessMap posterior_mean_map(const AdaptivePosterior& posterior,
                                                     const field::MapOptions& options = {});

// The posterior std upsampled at resolution_mm (bicubic, clipped at 0).
[[nodiscard]] field::ScalarField posterior_std_field(const AdaptivePosterior& posterior,
                                                     double resolution_mm);

// The std image: `options` with the colorbar labelled as a std, no iso-lines, and every probed
// point marked (white dot; flagged points as a red cross).
[[nodiscard]] cv::Mat render_posterior_std(const AdaptivePosterior& posterior, double resolution_mm,
                                           field::HeatmapOptions options);

struct PosteriorStdFiles {
  std::filesystem::path image;      // <stem>.png
  std::filesystem::path field_csv;  // <stem>_map.csv
  std::filesystem::path field_raw;  // <stem>_map.f32 (+ .json header)
  std::filesystem::path field_raw_header;
};

// Renders and writes the std image and its upsampled field (CSV and float32). Throws
// std::runtime_error naming a file that cannot be written.
PosteriorStdFiles write_posterior_std_files(const AdaptivePosterior& posterior,
                                            const std::filesystem::path& image, double resolution_mm,
                                            const field::HeatmapOptions& options);

}  // namespace palp::adaptive

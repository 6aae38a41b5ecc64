#include "palp/mapping/scan/maps/scan_map.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

#include "palp/mapping/adaptive/posterior_maps.hpp"
#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/colormap.hpp"
#include "palp/mapping/field/opencv.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"
#include "palp/mapping/scan/maps/continuous_map.hpp"
#include "palp/mapping/scan/maps/stiffness_surface.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {

double map_value_count(const RegionConfig& region, double resolution_mm) {
  // Samples at 0, r, 2r, ... up to the last grid point along each axis (bicubic_spline.hpp).
  const auto along = [&](int knots) {
    return std::floor((knots - 1) * region.step_mm / resolution_mm + 1e-9) + 1.0;
  };
  return along(region.nx()) * along(region.ny());
}

double finest_map_resolution_mm(const RegionConfig& region) {
  for (double decade = 0.01; decade < region.step_mm; decade *= 10.0) {
    for (const double mantissa : {2.0, 5.0, 10.0}) {
      const double r = decade * mantissa;
      if (r < region.step_mm && map_value_count(region, r) <= static_cast<double>(kMaxMapValues)) return r;
    }
  }
  return region.step_mm;
}

namespace {

// The maps of a scan from its stored samples and the config it ran with, and the heatmap
// options that title them.
struct BuiltMaps {
  ScanMaps maps;
  field::HeatmapOptions heatmap;
  std::string title_tail;  // " - <sample> - scan <id> - <date>"
};

// Throws NothingToMapError for samples of which not one was measured (every point flagged).
void require_measured_point(const storage::ScanRecord& scan,
                            const std::vector<storage::SampleRecord>& samples) {
  const auto measured = [](const storage::SampleRecord& s) {
    return s.flags == 0 && std::isfinite(s.stiffness_n_per_mm);
  };
  if (std::none_of(samples.begin(), samples.end(), measured)) {
    const bool no_contact = std::all_of(samples.begin(), samples.end(), [](const storage::SampleRecord& s) {
      return (s.flags & storage::sample_flags::kNoContact) != 0;
    });
    if (no_contact) {
      throw NothingToMapError(
          fmt::format("scan {}: no contact found at any of its {} points: check region.safe_z_mm and "
                      "probe.search_range_mm "
                      "against the sample height (the stage Z where the tip meets the sample)",
                      scan.id, samples.size()));
    }
    throw NothingToMapError(
        fmt::format("scan {}: every one of its {} points is flagged: nothing to map (see palpate "
                    "show {})",
                    scan.id, samples.size(), scan.id));
  }
}

// The scan's config, as it ran: the grid geometry comes from it, so points never probed (an
// interrupted scan, an adaptive one) show as missing rather than shrinking the map.
ScanConfig config_of(const storage::ScanRecord& scan) {
  return parse_scan_config(scan.config_text, fmt::format("scan {}", scan.id));
}

BuiltMaps build_maps(const storage::ScanRecord& scan, const ScanConfig& config, const MapInput& input,
                     double resolution_mm, const std::string& colormap) {
  const std::vector<storage::SampleRecord>& samples = input.samples;
  if (samples.empty()) throw std::invalid_argument(fmt::format("scan {} has no samples to map", scan.id));
  require_measured_point(scan, samples);
  if (map_value_count(config.region, resolution_mm) > static_cast<double>(kMaxMapValues)) {
    throw std::invalid_argument(
        fmt::format("the map of scan {} at {:g} mm would have more than {} values; make it at "
                    "{:g} mm or coarser",
                    scan.id, resolution_mm, kMaxMapValues, finest_map_resolution_mm(config.region)));
  }
  field::MapOptions map_options;
  map_options.resolution_mm = resolution_mm;
  BuiltMaps built;
  // Raster: the measured grid (flagged and unprobed points masked). Adaptive: the GP posterior
  // mean on the same grid (model output everywhere, nothing masked), rebuilt by replaying the
  // samples in probe order, plus the posterior std image (posterior_maps.hpp).
  built.maps = build_scan_maps(config, input, map_options);
  built.heatmap.colormap = field::parse_colormap(colormap);
  built.heatmap.title =
      field::map_title(scan.sample_name, std::to_string(scan.id), scan.started_at.substr(0, 10));
  built.title_tail = built.heatmap.title.substr(std::string_view("Stiffness map").size());
  if (built.maps.posterior) built.heatmap.title = "Stiffness map (posterior mean)" + built.title_tail;
  built.heatmap.frame_label = coordinates_label(scan);
  return built;
}

// The database row of map files written for `scan_id` (stiffness or posterior std files).
template <typename Files>
storage::MapRecord map_record(std::int64_t scan_id, const char* kind, double resolution_mm,
                              const Files& files) {
  storage::MapRecord record;
  record.scan_id = scan_id;
  record.kind = kind;
  record.resolution_mm = resolution_mm;
  record.image_path = files.image.string();
  record.grid_csv_path = files.field_csv.string();
  record.grid_raw_path = files.field_raw.string();
  return record;
}

// The peaks of a map as the database stores them, ranked strongest first.
std::vector<storage::PeakRecord> peak_records(const std::vector<field::Peak>& peaks) {
  std::vector<storage::PeakRecord> out;
  for (std::size_t i = 0; i < peaks.size(); ++i) {
    const field::Peak& p = peaks[i];
    out.push_back({.rank = static_cast<int>(i) + 1,
                   .x_mm = p.x_mm,
                   .y_mm = p.y_mm,
                   .stiffness_n_per_mm = p.stiffness_n_per_mm,
                   .prominence_n_per_mm = p.prominence_n_per_mm,
                   .area_mm2 = p.area_mm2,
                   .diameter_mm = p.diameter_mm});
  }
  return out;
}

// The Young's modulus map's title and colour bar, in the files and in the console's images.
constexpr const char* kModulusTitle = "Young's modulus";
constexpr const char* kModulusLabel = "Young's modulus (kPa)";

// `input` with each sample's value to map (stiffness_n_per_mm) replaced by its `field`: the maps
// of the samples' other numbers on the same grid. Empty when no measured sample has one.
std::optional<MapInput> with_values_of(const MapInput& input, double storage::SampleRecord::*field) {
  MapInput side = input;
  side.bins.reset();
  bool any = false;
  for (storage::SampleRecord& s : side.samples) {
    s.stiffness_n_per_mm = s.*field;
    any = any || (std::isfinite(s.*field) && s.flags == 0);
  }
  if (!any) return std::nullopt;
  return side;
}

MapImageArea area_of(const field::FieldGeometry& g, const field::HeatmapLayout& layout) {
  return {.image_width_px = layout.image.width,
          .image_height_px = layout.image.height,
          .left_px = layout.map.x,
          .top_px = layout.map.y,
          .width_px = layout.map.width,
          .height_px = layout.map.height,
          .x_min_mm = g.x0_mm,
          .x_max_mm = g.x0_mm + layout.map.width / layout.px_per_mm_x,
          .y_min_mm = g.y0_mm,
          .y_max_mm = g.y0_mm + layout.map.height / layout.px_per_mm_y};
}

}  // namespace

std::optional<ModulusRange> measured_modulus_range(const std::vector<storage::SampleRecord>& samples) {
  std::vector<double> values;
  for (const storage::SampleRecord& s : samples)
    if (s.flags == 0 && std::isfinite(s.modulus_kpa)) values.push_back(s.modulus_kpa);
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  return ModulusRange{values.front(), values[values.size() / 2], values.back()};
}

nlohmann::json modulus_json(const ModulusMap& map) {
  nlohmann::json peaks = nlohmann::json::array();
  for (const field::Peak& p : map.peaks) {
    peaks.push_back({{"x_mm", p.x_mm},
                     {"y_mm", p.y_mm},
                     {"modulus_kpa", p.stiffness_n_per_mm},
                     {"prominence_kpa", p.prominence_n_per_mm},
                     {"area_mm2", p.area_mm2},
                     {"diameter_mm", p.diameter_mm}});
  }
  return {{"image", map.image.string()},
          {"min_kpa", map.min_kpa},
          {"median_kpa", map.median_kpa},
          {"max_kpa", map.max_kpa},
          {"peaks", peaks}};
}

std::string coordinates_label(const storage::ScanRecord& scan) {
  if (scan.registration_calibration_id) {
    return fmt::format("sample coordinates (registration {})", *scan.registration_calibration_id);
  }
  return "stage coordinates (unregistered)";
}

MapImageArea map_image_area(const storage::ScanRecord& scan, const MapImageOptions& options) {
  const ScanConfig config = config_of(scan);
  // The grid as the spline samples it, laid out as render_heatmap lays out any field of it.
  const field::FieldGeometry g =
      field::SplineUpsampler(region_geometry(config.region), options.resolution_mm).output_geometry();
  return area_of(g, field::heatmap_layout(g, field::HeatmapOptions{}));
}

MapImage render_scan_map_image(const storage::ScanRecord& scan,
                               const std::vector<storage::SampleRecord>& samples,
                               const MapImageOptions& options) {
  const ScanConfig config = config_of(scan);
  MapInput input = map_input(config, samples);
  const bool modulus = options.quantity == MapQuantity::kModulus;
  if (modulus) {
    std::optional<MapInput> moduli = with_values_of(input, &storage::SampleRecord::modulus_kpa);
    if (!moduli) {
      throw NothingToMapError(fmt::format(
          "scan {}: none of its {} points has a measured Young's modulus (the modulus is fitted to "
          "a probe's curve: probe.method = \"curve\"): no modulus map",
          scan.id, samples.size()));
    }
    input = std::move(*moduli);
  }
  BuiltMaps built = build_maps(scan, config, input, options.resolution_mm, options.colormap);
  const field::StiffnessMap& map = built.maps.stiffness;
  if (modulus) {
    built.heatmap.title = kModulusTitle + built.title_tail;
    built.heatmap.colorbar_label = kModulusLabel;
  }
  built.heatmap.value_min = options.value_min_n_per_mm;
  built.heatmap.value_max = options.value_max_n_per_mm;
  const field::HeatmapOptions heatmap = field::heatmap_options_for(map, built.heatmap);
  const cv::Mat image = field::render_heatmap(map.field, field::overlay_of(map), heatmap);
  MapImage out;  // the field is not empty: render_heatmap refuses an empty one
  const auto [lo, hi] = std::minmax_element(map.field.values.begin(), map.field.values.end());
  out.field_min_n_per_mm = *lo;
  out.field_max_n_per_mm = *hi;
  out.area = area_of(map.field.geometry, field::heatmap_layout(map.field.geometry, heatmap));
  if (!cv::imencode(".png", image, out.png)) {
    throw std::runtime_error(fmt::format("the map image of scan {} could not be encoded", scan.id));
  }
  return out;
}

PosteriorImage render_scan_posterior_image(const storage::ScanRecord& scan,
                                           const std::vector<storage::SampleRecord>& samples,
                                           double resolution_mm) {
  const ScanConfig config = config_of(scan);
  const MapInput input = map_input(config, samples);
  if (input.model != MapInput::Model::kPosterior) {
    throw NotAdaptiveError(fmt::format("scan {} is a raster scan: it has no posterior", scan.id));
  }
  BuiltMaps built = build_maps(scan, config, input, resolution_mm, "viridis");
  if (!built.maps.posterior) {
    throw NotAdaptiveError(fmt::format("scan {} has no posterior", scan.id));
  }
  field::HeatmapOptions options = built.heatmap;
  options.title = "Posterior std" + built.title_tail;
  const cv::Mat image = adaptive::render_posterior_std(*built.maps.posterior, resolution_mm, options);
  PosteriorImage out;
  if (!cv::imencode(".png", image, out.png)) {
    throw std::runtime_error(fmt::format("the posterior std image of scan {} could not be encoded", scan.id));
  }
  out.posterior = std::move(*built.maps.posterior);
  return out;
}

namespace {

// NothingToMapError for a continuous scan with no reading on the grid.
void require_binned_readings(const storage::ScanRecord& scan, const MapInput& input) {
  if (!input.bins) return;
  if (input.readings == 0)
    throw NothingToMapError(fmt::format("scan {}: no sliding readings stored: nothing to map", scan.id));
  if (input.samples.empty())
    throw NothingToMapError(
        fmt::format("scan {}: none of its {} readings lies on the grid (or all were taken in a feed hold)",
                    scan.id, input.readings));
}

}  // namespace

void require_something_to_map(storage::Repository& repository, std::int64_t scan_id) {
  const auto scan = repository.get_scan(scan_id);
  if (!scan) throw std::invalid_argument(fmt::format("scan {} does not exist", scan_id));
  const MapInput input = map_input(repository, *scan);
  require_binned_readings(*scan, input);
  if (!input.samples.empty()) require_measured_point(*scan, input.samples);
}

MapReport make_scan_map(storage::Repository& repository, const MapRequest& request) {
  const auto scan = repository.get_scan(request.scan_id);
  if (!scan) throw std::invalid_argument(fmt::format("scan {} does not exist", request.scan_id));
  const MapInput input = map_input(repository, *scan);
  require_binned_readings(*scan, input);
  BuiltMaps built = build_maps(*scan, config_of(*scan), input, request.resolution_mm, request.colormap);
  const std::optional<ContinuousBins>& bins = input.bins;
  ScanMaps& maps = built.maps;
  const field::StiffnessMap& map = maps.stiffness;
  const field::HeatmapOptions& heatmap = built.heatmap;
  const std::string& title_tail = built.title_tail;
  std::filesystem::path image = request.image;
  if (image.empty()) {
    image = request.default_directory / fmt::format("scan_{}.png", scan->id);
  }
  const field::MapFiles files = field::write_map_files(map, image, heatmap);

  const storage::MapRecord record = map_record(scan->id, "stiffness", request.resolution_mm, files);
  MapReport report;
  report.map_id = repository.store_map(record, peak_records(map.peaks));
  report.image = files.image;
  report.data_files = {files.field_csv, files.grid_csv, files.field_raw, files.field_raw_header};
  report.peaks = map.peaks;

  if (bins) {
    // The friction ratio on the same grid and spline; its peaks would mean nothing, so none.
    std::vector<field::GridRecord> records = bins->friction_ratio.records();
    if (!records.empty()) {
      field::MapOptions friction_options;
      friction_options.resolution_mm = request.resolution_mm;
      field::StiffnessMap friction = field::build_stiffness_map(
          field::StiffnessGrid::from_records(bins->friction_ratio.geometry(), records), friction_options);
      friction.peaks.clear();
      field::HeatmapOptions friction_heatmap = heatmap;
      friction_heatmap.title = "Friction ratio (friction / normal)" + title_tail;
      friction_heatmap.colorbar_label = "friction / normal (-)";
      friction_heatmap.contours = false;
      std::filesystem::path friction_image = files.image;
      friction_image.replace_extension();
      friction_image += "_friction.png";
      const field::MapFiles friction_files =
          field::write_map_files(friction, friction_image, friction_heatmap);
      report.friction_ratio_map_id = repository.store_map(
          map_record(scan->id, "friction_ratio", request.resolution_mm, friction_files), {});
      report.friction_ratio_image = friction_files.image;
      report.data_files.insert(report.data_files.end(),
                               {friction_files.field_csv, friction_files.grid_csv, friction_files.field_raw,
                                friction_files.field_raw_header});
    }
    std::filesystem::path bins_csv = files.image;
    bins_csv.replace_extension();
    bins_csv += "_bins.csv";
    write_bins_csv(*bins, bins_csv);
    report.data_files.push_back(bins_csv);
  }

  // The samples' own numbers on the same grid: Young's modulus (with its peaks) and the fitted
  // contact heights (a topography), each a map of its own beside the stiffness map.
  const ScanConfig config = config_of(*scan);
  report.contact = contact_kind(input.samples);
  const auto side_map =
      [&](const MapInput& source, double storage::SampleRecord::*field, const char* suffix,
          const std::string& title, const std::string& unit_label,
          bool with_peaks) -> std::optional<std::pair<field::StiffnessMap, field::MapFiles>> {
    const std::optional<MapInput> side = with_values_of(source, field);
    if (!side) return std::nullopt;
    field::MapOptions options;
    options.resolution_mm = request.resolution_mm;
    ScanMaps side_maps = build_scan_maps(config, *side, options);
    if (!with_peaks) side_maps.stiffness.peaks.clear();
    field::HeatmapOptions side_heatmap = heatmap;
    side_heatmap.title = title + title_tail;
    side_heatmap.colorbar_label = unit_label;
    side_heatmap.contours = with_peaks;
    std::filesystem::path side_image = files.image;
    side_image.replace_extension();
    side_image += suffix;
    field::MapFiles side_files = field::write_map_files(side_maps.stiffness, side_image, side_heatmap);
    report.data_files.insert(report.data_files.end(), {side_files.field_csv, side_files.grid_csv,
                                                       side_files.field_raw, side_files.field_raw_header});
    return std::pair{std::move(side_maps.stiffness), std::move(side_files)};
  };
  if (auto modulus = side_map(input, &storage::SampleRecord::modulus_kpa, "_modulus.png", kModulusTitle,
                              kModulusLabel, true)) {
    ModulusMap m;
    m.image = modulus->second.image;
    m.peaks = modulus->first.peaks;
    // Stored as the stiffness map's are; the map's kind says their values are in kPa.
    m.map_id = repository.store_map(map_record(scan->id, "modulus", request.resolution_mm, modulus->second),
                                    peak_records(m.peaks));
    if (const std::optional<ModulusRange> range = measured_modulus_range(input.samples)) {
      m.min_kpa = range->min_kpa;
      m.median_kpa = range->median_kpa;
      m.max_kpa = range->max_kpa;
    }
    report.modulus = std::move(m);
  }
  if (report.contact != "threshold" && !bins) {
    // Where the numbers were read: the surface through the contacts where a point was read at it
    // (each curve's own contact lies deep over a hard inclusion, a dip the sample does not have).
    MapInput heights = input;
    for (storage::SampleRecord& s : heights.samples)
      if (std::isfinite(s.surface_z_mm)) s.contact_z_mm = s.surface_z_mm;
    if (auto contact =
            side_map(heights, &storage::SampleRecord::contact_z_mm, "_contact.png",
                     report.contact == "surface" ? "Contact height at the surface (stage Z)"
                                                 : "Contact height (stage Z)",
                     report.contact == "surface" ? "surface through the fitted contacts, stage Z (mm)"
                                                 : "fitted contact, stage Z (mm)",
                     false)) {
      report.contact_image = contact->second.image;
    }
  }

  if (maps.posterior) {
    field::HeatmapOptions std_heatmap = heatmap;
    std_heatmap.title = "Posterior std" + title_tail;
    std::filesystem::path std_image = files.image;
    std_image.replace_extension();
    std_image += "_std.png";
    const adaptive::PosteriorStdFiles std_files =
        adaptive::write_posterior_std_files(*maps.posterior, std_image, request.resolution_mm, std_heatmap);
    report.posterior_std_map_id =
        repository.store_map(map_record(scan->id, "posterior_std", request.resolution_mm, std_files), {});
    report.posterior_std_image = std_files.image;
    report.data_files.insert(report.data_files.end(),
                             {std_files.field_csv, std_files.field_raw, std_files.field_raw_header});
  }
  return report;
}

}  // namespace palp::scan

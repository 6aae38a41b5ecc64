#pragma once
// Making the stiffness map of a stored scan: shared by `palpate map`, the end of a scan run
// (`palpate scan`, the console) and the console's map images.

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "palp/mapping/adaptive/posterior_maps.hpp"
#include "palp/mapping/field/peak_json.hpp"
#include "palp/mapping/scan/maps/map_input.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

// The most values a map may have: 20 million, 160 MB as doubles and a few times that while it
// is fitted, searched for peaks and written (a 447 x 447 mm scan at the default 0.1 mm). A finer
// map of a larger scan is refused, naming a resolution that fits.
inline constexpr long long kMaxMapValues = 20'000'000;

// How many values the map of `region` has at `resolution_mm` (as the spline samples it).
[[nodiscard]] double map_value_count(const RegionConfig& region, double resolution_mm);
// The finest of 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, ... mm (and at last the grid step itself)
// at which the map of `region` has at most kMaxMapValues values.
[[nodiscard]] double finest_map_resolution_mm(const RegionConfig& region);

struct MapRequest {
  std::int64_t scan_id = 0;
  std::filesystem::path image;                    // empty: scan_<ID>.png in default_directory
  std::filesystem::path default_directory = ".";  // the database's folder
  double resolution_mm = 0.1;
  std::string colormap = "viridis";
};

// Young's modulus on the stiffness map's grid and spline (docs/measurement.md), in kPa: for the
// scans whose samples carry one (fitted curves; continuous bins from the force at the known
// depth).
struct ModulusMap {
  std::int64_t map_id = 0;  // maps.kind "modulus"
  std::filesystem::path image;
  double min_kpa = 0.0;  // over the measured points
  double median_kpa = 0.0;
  double max_kpa = 0.0;
  std::vector<field::Peak> peaks;  // strongest first; values in kPa (stiffness_n_per_mm holds kPa)
};
// The moduli of the measured (unflagged) samples that have one: min, median (the upper middle
// one) and max, kPa. Empty when none has.
struct ModulusRange {
  double min_kpa = 0.0;
  double median_kpa = 0.0;
  double max_kpa = 0.0;
};
std::optional<ModulusRange> measured_modulus_range(const std::vector<storage::SampleRecord>& samples);

// {"image", "min_kpa", "median_kpa", "max_kpa", "peaks": [{"x_mm", "y_mm", "modulus_kpa",
// "prominence_kpa", "area_mm2", "diameter_mm"}]}
nlohmann::json modulus_json(const ModulusMap& map);

struct MapReport {
  std::int64_t map_id = 0;
  std::filesystem::path image;
  std::vector<std::filesystem::path> data_files;  // CSV and float32 grids
  std::vector<field::Peak> peaks;                 // strongest first; `nlohmann::json j = peaks;` for output
  // Adaptive scans: the posterior std image (maps.kind "posterior_std"); empty otherwise.
  std::int64_t posterior_std_map_id = 0;
  std::filesystem::path posterior_std_image;
  // Continuous scans: the friction-ratio image (maps.kind "friction_ratio"); empty otherwise.
  std::int64_t friction_ratio_map_id = 0;
  std::filesystem::path friction_ratio_image;
  // "surface": the numbers are read at the surface through the fitted contacts
  // (stiffness_surface.hpp); "fit": at each curve's fitted contact point; "threshold": at the
  // threshold crossing (probe.method = "threshold", or a scan stored before curves: no modulus,
  // and on soft silicone a stiffness 1.6-3.2 times that at the true depth).
  std::string contact = "fit";
  std::optional<ModulusMap> modulus;
  // The fitted contact heights on the same grid (stage Z, mm): a topography of the surface.
  std::filesystem::path contact_image;
};

// The coordinates a scan's samples, maps and peaks are in: "sample coordinates (registration
// N)" for a scan run with a registration, else "stage coordinates (unregistered)".
std::string coordinates_label(const storage::ScanRecord& scan);

// A scan with samples but not one measured point (every point flagged, e.g. no contact
// anywhere): nothing to map. The CLI reports it as a failure of the scan, not of the arguments.
class NothingToMapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Builds the map from what the stored scan has to map (map_input.hpp: its samples, or a
// continuous scan's binned readings, plus the friction-ratio map and the bins' CSV), writes the image and grid files,
// stores the map and its peaks. Throws std::invalid_argument for a scan without samples, a bad option or a
// map of more than kMaxMapValues values, NothingToMapError for one whose every point is flagged.
MapReport make_scan_map(storage::Repository& repository, const MapRequest& request);

// What make_scan_map refuses as NothingToMapError, checked without making the map (a scan run
// with --no-map ends as a failure when it found no contact anywhere, as its map would).
void require_something_to_map(storage::Repository& repository, std::int64_t scan_id);

// What a map image shows: the stiffness (N/mm), or the Young's modulus map make_scan_map writes
// beside it (kPa; `<image>_modulus.png`).
enum class MapQuantity { kStiffness, kModulus };

// How the console draws a map image: the colour range unset is the map's own; set, it is one
// range shared by several images (maps compared side by side), in the quantity's unit (N/mm,
// or kPa for the modulus).
struct MapImageOptions {
  double resolution_mm = 0.1;
  std::string colormap = "viridis";
  MapQuantity quantity = MapQuantity::kStiffness;
  std::optional<double> value_min_n_per_mm, value_max_n_per_mm;
};

// Where the map lies in a map image (pixels from the top left; the title, axes and colour bar
// around it) and the scan coordinates its edges stand for: what turns a click on the image
// into a point of the scan.
struct MapImageArea {
  int image_width_px = 0;
  int image_height_px = 0;
  int left_px = 0;
  int top_px = 0;
  int width_px = 0;
  int height_px = 0;
  double x_min_mm = 0.0;  // at the map's left edge
  double x_max_mm = 0.0;  // right edge
  double y_min_mm = 0.0;  // bottom edge
  double y_max_mm = 0.0;  // top edge
  bool operator==(const MapImageArea&) const = default;
};

struct MapImage {
  std::vector<unsigned char> png;
  // The map's own value range, whatever colour range it was drawn with (kPa for the modulus).
  double field_min_n_per_mm = 0.0;
  double field_max_n_per_mm = 0.0;
  MapImageArea area;
};

// The area of any map image of `scan` drawn with `options`: it depends on the scan's region
// only, so it is known before there is anything to map. Throws core::ConfigError for a stored
// config that no longer parses.
MapImageArea map_image_area(const storage::ScanRecord& scan, const MapImageOptions& options = {});

// The same stiffness (or modulus) map of `scan` from `samples` (its samples so far, in probe
// order) as PNG bytes, written and stored nowhere: the console's live, history and compare
// views. Throws as make_scan_map does (NothingToMapError too for a modulus map of samples none
// of which has a measured modulus), and core::ConfigError ("value range") for a colour range
// that is not finite or not increasing.
MapImage render_scan_map_image(const storage::ScanRecord& scan,
                               const std::vector<storage::SampleRecord>& samples,
                               const MapImageOptions& options = {});

// An adaptive scan's Gaussian-process posterior from `samples` (its samples so far, in probe
// order), as its std image (the probed points marked) and the posterior on the scan's grid: the
// console's live view of an adaptive scan. Throws NotAdaptiveError for a raster scan, else as
// render_scan_map_image does.
struct PosteriorImage {
  std::vector<unsigned char> png;
  adaptive::AdaptivePosterior posterior;
};
class NotAdaptiveError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};
PosteriorImage render_scan_posterior_image(const storage::ScanRecord& scan,
                                           const std::vector<storage::SampleRecord>& samples,
                                           double resolution_mm = 0.1);

}  // namespace palp::scan

#include "palp/mapping/scan/maps/continuous_map.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "palp/core/indentation.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"

namespace palp::scan {

StoredContinuous load_continuous(storage::Repository& repository, std::int64_t scan_id) {
  StoredContinuous out;
  out.lines = repository.list_lines(scan_id);
  out.readings = repository.list_readings(scan_id);
  if (!out.lines.empty() && out.lines.front().axis == "y") out.axis = field::RowAxis::kY;
  return out;
}

ContinuousBins bin_stored(const ScanConfig& config, const StoredContinuous& stored) {
  return bin_readings(stored.readings, region_geometry(config.region), config.continuous.bin_mm,
                      config.probe.depth_mm, stored.axis);
}

std::vector<storage::SampleRecord> continuous_grid_samples(const ScanConfig& config,
                                                           const ContinuousBins& bins) {
  std::vector<storage::SampleRecord> out;
  const field::FieldGeometry& g = bins.stiffness.geometry();
  const core::IndentedSample sample = config.indented_sample();
  const double depth_m = core::mm_to_m(config.probe.depth_mm);
  std::int64_t order = 0;
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      if (bins.stiffness.count(ix, iy) == 0) continue;
      storage::SampleRecord s;
      s.ix = ix;
      s.iy = iy;
      s.x_mm = g.x0_mm + ix * g.step_mm;
      s.y_mm = g.y0_mm + iy * g.step_mm;
      s.depth_mm = config.probe.depth_mm;
      s.stiffness_n_per_mm = bins.stiffness.mean(ix, iy);
      s.normal_force_n = s.stiffness_n_per_mm * config.probe.depth_mm;
      // A line has no curve to fit: E is the one that gives its force at the known depth.
      const double e_pa = core::modulus_from_force_pa(sample, s.normal_force_n, depth_m);
      if (std::isfinite(e_pa) && e_pa > 0.0) s.modulus_kpa = e_pa * 1e-3;
      s.probe_order = order++;
      s.strategy = "continuous";
      out.push_back(s);
    }
  }
  return out;
}

ContinuousMapInput continuous_map_input(storage::Repository& repository, const storage::ScanRecord& scan) {
  const ScanConfig config = parse_scan_config(scan.config_text, fmt::format("scan {}", scan.id));
  const StoredContinuous stored = load_continuous(repository, scan.id);
  ContinuousBins bins = bin_stored(config, stored);
  std::vector<storage::SampleRecord> samples = continuous_grid_samples(config, bins);
  return {std::move(bins), std::move(samples), stored.readings.size()};
}

void write_bins_csv(const ContinuousBins& bins, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(fmt::format("cannot write {}", path.string()));
  out << "ix,iy,x_mm,y_mm,count,stiffness_n_per_mm,stiffness_spread_n_per_mm,friction_count,friction_ratio,"
         "friction_ratio_spread\n";
  const field::FieldGeometry& g = bins.stiffness.geometry();
  const auto value = [](int count, double v) { return count > 0 ? fmt::format("{:.6g}", v) : std::string(); };
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      const int n = bins.stiffness.count(ix, iy);
      const int m = bins.friction_ratio.count(ix, iy);
      out << fmt::format("{},{},{:.6g},{:.6g},{},{},{},{},{},{}\n", ix, iy, g.x0_mm + ix * g.step_mm,
                         g.y0_mm + iy * g.step_mm, n, value(n, bins.stiffness.mean(ix, iy)),
                         value(n, bins.stiffness.spread(ix, iy)), m,
                         value(m, bins.friction_ratio.mean(ix, iy)),
                         value(m, bins.friction_ratio.spread(ix, iy)));
    }
  }
  out.flush();
  if (!out) throw std::runtime_error(fmt::format("cannot write {}", path.string()));
}

}  // namespace palp::scan

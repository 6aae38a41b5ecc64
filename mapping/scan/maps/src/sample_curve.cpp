#include "palp/mapping/scan/maps/sample_curve.hpp"

#include <cmath>
#include <limits>

#include "palp/mapping/scan/maps/map_input.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"

namespace palp::scan {

std::optional<std::size_t> pick_sample(const std::vector<storage::SampleRecord>& samples,
                                       const CurveWhere& where) {
  std::optional<std::size_t> best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const storage::SampleRecord& s = samples[i];
    if (const auto* at = std::get_if<storage::GridIndex>(&where)) {
      if (s.ix == at->ix && s.iy == at->iy) best = i;
      continue;
    }
    const PointMm& p = std::get<PointMm>(where);
    const double d2 = (s.x_mm - p.x_mm) * (s.x_mm - p.x_mm) + (s.y_mm - p.y_mm) * (s.y_mm - p.y_mm);
    if (std::isfinite(d2) && d2 <= best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  return best;
}

std::optional<SampleCurve> find_sample_curve(storage::Repository& repository, const storage::ScanRecord& scan,
                                             const CurveWhere& where) {
  MapInput input = map_input(repository, scan);
  const std::optional<std::size_t> picked = pick_sample(input.samples, where);
  if (!picked) return std::nullopt;
  SampleCurve curve;
  curve.sample = std::move(input.samples[*picked]);
  const storage::SampleRecord& s = curve.sample;
  // A continuous scan's grid points are bins of readings, not stored samples (id 0): no curve.
  if (s.id != 0) {
    for (const storage::CurveReadingRecord& r : repository.list_curve(s.id))
      curve.readings.push_back({s.id, s.ix, s.iy, s.x_mm, s.y_mm,
                                std::isfinite(s.surface_z_mm) ? s.surface_z_mm : s.contact_z_mm, r});
  }
  curve.fitted_contact = s.contact_method == "fit" && !curve.readings.empty();
  return curve;
}

nlohmann::json sample_curve_json(const storage::ScanRecord& scan, const SampleCurve& curve) {
  nlohmann::json flags = nlohmann::json::array();
  for (std::size_t bit = 0; bit < storage::sample_flags::kNames.size(); ++bit)
    if ((curve.sample.flags & (1u << bit)) != 0) flags.push_back(storage::sample_flags::kNames[bit]);
  const auto& columns = curve_reading_columns();
  return {{"scan_id", scan.id},
          {"sample", sample_row(curve.sample)},
          {"flag_names", flags},
          {"contact", !curve.fitted_contact                      ? "threshold_crossing"
                      : std::isfinite(curve.sample.surface_z_mm) ? "surface"
                                                                 : "fit"},
          {"columns", column_names(columns)},
          {"readings", curve_rows(columns, curve.readings)}};
}

}  // namespace palp::scan

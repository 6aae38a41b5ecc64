#include "palp/mapping/scan/maps/stiffness_surface.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "palp/core/contact_fit.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/field/contact_surface.hpp"
#include "palp/mapping/field/median.hpp"

namespace palp::scan {
namespace {

// The stage position a sample was probed at: its stage columns with a registration, else its
// point (which is then the stage's).
double stage_x(const storage::SampleRecord& s) { return std::isfinite(s.stage_x_mm) ? s.stage_x_mm : s.x_mm; }
double stage_y(const storage::SampleRecord& s) { return std::isfinite(s.stage_y_mm) ? s.stage_y_mm : s.y_mm; }

bool fitted(const storage::SampleRecord& s) {
  return s.flags == 0 && s.contact_method == "fit" && std::isfinite(s.contact_z_mm) &&
         std::isfinite(stage_x(s)) && std::isfinite(stage_y(s));
}

StiffnessSurface not_held(StiffnessSurface out, std::string reason) {
  out.held = false;
  out.reason = std::move(reason);
  out.updated.clear();
  out.read = 0;
  return out;
}

}  // namespace

StiffnessSurface read_at_surface(const ScanConfig& config, const std::vector<storage::SampleRecord>& samples,
                                 const CurveOf& curve_of) {
  StiffnessSurface out;
  if (config.scan.strategy == Strategy::kContinuous)
    return not_held(out, "a continuous scan's lines slide below its registered surface");
  if (config.probe.method != ProbeMethod::kCurve)
    return not_held(out, "its contacts are threshold crossings, not fitted to curves");
  std::vector<double> moduli;
  for (const storage::SampleRecord& s : samples)
    if (fitted(s) && std::isfinite(s.modulus_kpa)) moduli.push_back(s.modulus_kpa);
  const double modulus_limit_kpa = kMaxSurfaceModulusRatio * field::median(moduli);
  std::vector<field::SurfacePoint> points;
  std::vector<double> sigmas;
  for (const storage::SampleRecord& s : samples) {
    if (!fitted(s)) continue;
    if (!(s.modulus_kpa <= modulus_limit_kpa)) {
      ++out.inclusion_contacts;
      continue;
    }
    points.push_back({stage_x(s), stage_y(s), s.contact_z_mm});
    if (std::isfinite(s.contact_sigma_mm)) sigmas.push_back(s.contact_sigma_mm);
  }
  out.contacts = static_cast<int>(points.size());
  if (out.contacts < kMinSurfaceContacts)
    return not_held(out, fmt::format("{} fitted contacts, fewer than the {} a surface needs", out.contacts,
                                     kMinSurfaceContacts));
  const field::ContactSurface surface = field::ContactSurface::fit(points);
  out.degree = surface.degree();
  out.outliers = surface.outliers();
  out.scatter_mm = surface.residual_scale_mm();
  out.contact_sigma_mm = field::median(sigmas);
  if (!(out.scatter_mm <= kMaxScatterRatio * out.contact_sigma_mm))
    return not_held(out,
                    fmt::format("the contacts scatter {:.4f} mm about the smoothest surface through them, "
                                "more than {:g} times their own uncertainty ({:.4f} mm): not one smooth "
                                "surface",
                                out.scatter_mm, kMaxScatterRatio, out.contact_sigma_mm));
  out.held = true;

  const core::IndentedSample indented = config.indented_sample();
  const core::ContactFitOptions options = config.curve_fit_options();  // as the probe cycle fits
  const double depth_m = core::mm_to_m(config.probe.depth_mm);
  const double window_m = core::mm_to_m(kReadOffHalfWindowMm);
  std::vector<core::CurvePoint> curve;
  for (const storage::SampleRecord& s : samples) {
    if (!fitted(s)) continue;
    const double x = stage_x(s);
    const double y = stage_y(s);
    // The press coordinate along the surface's normal: Z over n_z.
    const double n_z = 1.0 / std::hypot(1.0, surface.gradient(x, y).norm());
    curve.clear();
    for (const storage::CurveReadingRecord& r : curve_of(s))
      curve.push_back({core::mm_to_m(r.stage_z_mm) / n_z, r.normal_force_n});
    const double z_surface_mm = surface.height_mm(x, y);
    const double sigma_mm = surface.height_sigma_mm(x, y);
    // contact_z_mm and the surface are heights at the point, and on a slope a stroke along the
    // normal meets the sample beside it (probe_cycle.cpp): the curve's own contact, found again
    // in its own coordinates, moved by the difference of the two heights along the stroke (n_z
    // of it; 1 / n_z for a vertical stroke: 0.006 mm apart for 0.06 mm at 18 degrees). Put at
    // the height itself, the contact of a stroke 18 degrees off vertical would lie about 0.05 mm
    // off (the half millimetre the stroke runs beside the point, times the slope).
    const core::ContactFit own = core::fit_contact(curve, indented, options);
    if (own.status == core::ContactFitStatus::kNoContact) {
      ++out.unread;
      continue;
    }
    const double contact_m = own.z_contact_m + core::mm_to_m(z_surface_mm - s.contact_z_mm) * n_z;
    const core::ContactFit fit =
        core::fit_at_contact(curve, indented, contact_m, core::mm_to_m(sigma_mm), options);
    const double force_n = core::force_at_depth_n(curve, fit, depth_m, window_m);
    if (!fit.fitted() || !std::isfinite(force_n)) {
      ++out.unread;
      continue;
    }
    storage::SampleRecord u = s;
    u.surface_z_mm = z_surface_mm;
    u.surface_sigma_mm = sigma_mm;
    u.normal_force_n = force_n;
    u.stiffness_n_per_mm = force_n / config.probe.depth_mm;
    u.modulus_kpa = fit.modulus_pa * 1e-3;
    u.baseline_n = fit.baseline_n;
    u.fit_rms_n = fit.rms_n;
    out.updated.push_back(std::move(u));
  }
  out.read = static_cast<int>(out.updated.size());
  return out;
}

StiffnessSurface store_surface_readings(storage::Repository& repository, std::int64_t scan_id,
                                        const ScanConfig& config) {
  const std::vector<storage::SampleRecord> samples = repository.list_samples(scan_id);
  StiffnessSurface out = read_at_surface(
      config, samples, [&](const storage::SampleRecord& s) { return repository.list_curve(s.id); });
  if (out.held && !out.updated.empty()) repository.update_sample_readings(scan_id, out.updated);
  return out;
}

std::string contact_kind(const std::vector<storage::SampleRecord>& samples) {
  const auto any = [&](const auto& pred) { return std::any_of(samples.begin(), samples.end(), pred); };
  if (any([](const storage::SampleRecord& s) { return std::isfinite(s.surface_z_mm); })) return "surface";
  if (any([](const storage::SampleRecord& s) { return s.contact_method == "fit"; })) return "fit";
  return "threshold";
}

std::string describe(const StiffnessSurface& s) {
  if (!s.held) return "each point's numbers are read at its own fitted contact: " + s.reason;
  std::string text = fmt::format(
      "the surface through {} fitted contacts (a polynomial of degree {}, {} left out as outliers, {} over "
      "harder spots) lies within {:.4f} mm of them (one contact's own uncertainty: {:.4f} mm); {} point{} "
      "read at it",
      s.contacts, s.degree, s.outliers, s.inclusion_contacts, s.scatter_mm, s.contact_sigma_mm, s.read,
      s.read == 1 ? "" : "s");
  if (s.unread > 0)
    text += fmt::format(", {} at {} own contact (the curve does not reach the depth below the surface)",
                        s.unread, s.unread == 1 ? "its" : "their");
  return text;
}

}  // namespace palp::scan

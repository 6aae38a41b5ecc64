#include "palp/mapping/scan/probe/surface_registration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"
#include "palp/storage/records.hpp"

namespace palp::scan {
namespace {

// Contacts within this many lattice steps of the next point predict its height.
constexpr double kPredictionRadiusSteps = 2.5;
// The registration's strokes start at least this far above the expected contact. The contact
// fitted to a stroke with 0.25 mm of baseline before it (probe.curve_lead_mm, the default) lies
// 0.005 mm shallow on 90 kPa (the median over 10 seeds of 45 points), with 0.5 mm it is unbiased
// and scatters 0.020 mm instead of 0.023 mm (E 0.989 -> 1.000 there); the lines' depth, and so
// the continuous E, inherit the registration's error (dE / E = 1.5 dz / d). A raster's every
// probe cannot afford the 0.2 s it costs; a registration's 36 contacts can.
constexpr double kRegistrationLeadMm = 0.5;
// At most this many no-contact points are named in a failure message.
constexpr int kNamedMisses = 5;

devices::DeviceError interrupted() {
  return devices::make_error(devices::DeviceErrorKind::kInterrupted, "surface registration",
                             "surface registration stopped; nothing fitted");
}

using rig::detail::elapsed_s;

// A plane through the contacts found near (x, y), or nothing when fewer than 3 off one line.
std::optional<double> predicted_contact(std::span<const LatticeContact> done, double x_mm, double y_mm,
                                        double radius_mm) {
  std::vector<field::SurfacePoint> near;
  for (const auto& c : done) {
    if (!c.contact_z_mm) continue;
    if (std::hypot(c.stage_x_mm - x_mm, c.stage_y_mm - y_mm) <= radius_mm)
      near.push_back({c.stage_x_mm, c.stage_y_mm, *c.contact_z_mm});
  }
  if (near.size() < 3) return std::nullopt;
  const field::FittedSurface plane =
      field::FittedSurface::fit(near, {.min_spline_points = std::numeric_limits<int>::max()});
  return plane.height_mm(x_mm, y_mm);
}

// The stored contacts of an earlier run must be the lattice's first points: the same lattice
// indices at the same stage positions (to a micrometre, as stored).
void check_found_prefix(const std::vector<LatticeContact>& lattice, std::span<const LatticeContact> found,
                        const SurfaceRegistrationOptions& options) {
  if (found.size() > lattice.size()) {
    throw std::invalid_argument(
        fmt::format("surface registration: {} stored contacts for a lattice of {} points (continuous."
                    "registration_step_mm = {:g})",
                    found.size(), lattice.size(), options.registration_step_mm));
  }
  constexpr double kSameMm = 1e-3;
  for (std::size_t i = 0; i < found.size(); ++i) {
    const LatticeContact& a = lattice[i];
    const LatticeContact& b = found[i];
    if (a.ix != b.ix || a.iy != b.iy || std::abs(a.stage_x_mm - b.stage_x_mm) > kSameMm ||
        std::abs(a.stage_y_mm - b.stage_y_mm) > kSameMm) {
      throw std::invalid_argument(fmt::format(
          "surface registration: stored contact {} is lattice point ({}, {}) at stage ({:g}, {:g}) mm, "
          "the lattice's point {} is ({}, {}) at ({:g}, {:g}) mm",
          i, b.ix, b.iy, b.stage_x_mm, b.stage_y_mm, i, a.ix, a.iy, a.stage_x_mm, a.stage_y_mm));
    }
  }
}

bool tare_at(TarePolicy policy, std::size_t index, bool row_start) {
  switch (policy) {
    case TarePolicy::kEveryPoint: return true;
    case TarePolicy::kEveryRow: return row_start;
    case TarePolicy::kOnce: return index == 0;
    case TarePolicy::kNever: return false;
  }
  return false;
}

}  // namespace

void SurfaceRegistrationOptions::validate() const {
  if (!(registration_step_mm >= 0.5 && registration_step_mm <= 200.0)) {
    throw std::invalid_argument(
        fmt::format("continuous.registration_step_mm = {}: must be in [0.5, 200] mm", registration_step_mm));
  }
}

int SurfaceRegistration::contacts() const {
  return static_cast<int>(
      std::count_if(lattice.begin(), lattice.end(), [](const auto& c) { return !c.no_contact(); }));
}

std::vector<LatticeContact> registration_lattice(const RegionConfig& region,
                                                 const CalibrationConfig& calibration,
                                                 const SurfaceRegistrationOptions& options) {
  options.validate();
  if (auto problem = registration_lattice_size_problem(region.size_mm, options.registration_step_mm))
    throw std::invalid_argument("continuous.registration_step_mm: " + *problem);
  const int nx = registration_intervals(region.size_mm[0], options.registration_step_mm);
  const int ny = registration_intervals(region.size_mm[1], options.registration_step_mm);
  const double dx = nx > 0 ? region.size_mm[0] / nx : 0.0;
  const double dy = ny > 0 ? region.size_mm[1] / ny : 0.0;
  std::vector<LatticeContact> lattice;
  lattice.reserve(static_cast<std::size_t>(nx + 1) * static_cast<std::size_t>(ny + 1));
  for (int iy = 0; iy <= ny; ++iy) {
    for (int k = 0; k <= nx; ++k) {
      const int ix = iy % 2 == 0 ? k : nx - k;
      LatticeContact c;
      c.ix = ix;
      c.iy = iy;
      // The far edge exactly, not origin + n * (size / n) with its rounding.
      c.x_mm = ix == nx ? region.origin_mm[0] + region.size_mm[0] : region.origin_mm[0] + ix * dx;
      c.y_mm = iy == ny ? region.origin_mm[1] + region.size_mm[1] : region.origin_mm[1] + iy * dy;
      const Array2 stage = stage_xy_mm(calibration, c.x_mm, c.y_mm);
      c.stage_x_mm = stage[0];
      c.stage_y_mm = stage[1];
      lattice.push_back(c);
    }
  }
  return lattice;
}

storage::SurfaceContactRecord contact_record(std::size_t index, const LatticeContact& c) {
  storage::SurfaceContactRecord r;
  r.point_order = static_cast<int>(index);
  r.ix = c.ix;
  r.iy = c.iy;
  r.x_mm = c.x_mm;
  r.y_mm = c.y_mm;
  r.stage_x_mm = c.stage_x_mm;
  r.stage_y_mm = c.stage_y_mm;
  r.contact_z_mm = c.contact_z_mm.value_or(storage::kMissing);
  r.contact_sigma_mm = c.contact_sigma_mm.value_or(storage::kMissing);
  return r;
}

std::vector<LatticeContact> lattice_of(const std::vector<storage::SurfaceContactRecord>& records) {
  std::vector<LatticeContact> out;
  out.reserve(records.size());
  for (const auto& r : records) {
    // Stored one by one in the lattice's order: the rows are its first points, none missing.
    if (r.point_order != static_cast<int>(out.size())) {
      throw std::invalid_argument(fmt::format(
          "scan {}: stored registration contact {} follows {} contacts; the stored lattice has a gap",
          r.scan_id, r.point_order, out.size()));
    }
    LatticeContact c;
    c.ix = r.ix;
    c.iy = r.iy;
    c.x_mm = r.x_mm;
    c.y_mm = r.y_mm;
    c.stage_x_mm = r.stage_x_mm;
    c.stage_y_mm = r.stage_y_mm;
    if (std::isfinite(r.contact_z_mm)) c.contact_z_mm = r.contact_z_mm;
    if (std::isfinite(r.contact_z_mm) && std::isfinite(r.contact_sigma_mm))
      c.contact_sigma_mm = r.contact_sigma_mm;
    out.push_back(c);
  }
  return out;
}

RegistrationAccuracy registration_accuracy(const SurfaceRegistration& registration) {
  RegistrationAccuracy a;
  a.lattice_points = static_cast<int>(registration.lattice.size());
  a.contacts = registration.contacts();
  a.residual_rms_mm = registration.surface.residual_rms_mm();
  a.residual_max_mm = registration.surface.residual_max_mm();
  std::vector<double> sigma;
  for (const auto& c : registration.lattice) {
    if (c.contact_z_mm && c.contact_sigma_mm) sigma.push_back(*c.contact_sigma_mm);
  }
  if (!sigma.empty()) {
    std::sort(sigma.begin(), sigma.end());
    const std::size_t mid = sigma.size() / 2;
    a.contact_sigma_median_mm = sigma.size() % 2 == 1 ? sigma[mid] : 0.5 * (sigma[mid - 1] + sigma[mid]);
    a.contact_sigma_max_mm = sigma.back();
  }
  return a;
}

SurfaceRegistration fit_registration(std::vector<LatticeContact> lattice, double search_range_mm) {
  std::vector<field::SurfacePoint> points;
  std::string misses;
  int missed = 0;
  for (const auto& c : lattice) {
    if (c.contact_z_mm) {
      points.push_back({c.stage_x_mm, c.stage_y_mm, *c.contact_z_mm});
    } else if (++missed <= kNamedMisses) {
      misses += fmt::format("{}({:g}, {:g})", misses.empty() ? "" : ", ", c.stage_x_mm, c.stage_y_mm);
    }
  }
  if (points.size() < 3) {
    throw SurfaceRegistrationFailed(fmt::format(
        "surface registration: {} of {} lattice points found contact within probe.search_range_mm = {:g} mm "
        "(none at stage {}{}); the surface fit needs at least 3",
        points.size(), lattice.size(), search_range_mm, misses, missed > kNamedMisses ? ", ..." : ""));
  }
  field::FittedSurface surface = field::FittedSurface::fit(points);
  return SurfaceRegistration{std::move(lattice), std::move(surface), 0.0, 0};
}

devices::Expected<SurfaceRegistration> register_surface(const ScanConfig& config, rig::Rig rig,
                                                        const core::Configuration& psi,
                                                        const SurfaceRegistrationOptions& options,
                                                        const std::atomic<bool>* stop,
                                                        std::span<const LatticeContact> found,
                                                        const ContactFound& on_contact) {
  std::vector<LatticeContact> lattice = registration_lattice(config.region, config.calibration, options);
  check_found_prefix(lattice, found, options);
  for (std::size_t i = 0; i < found.size(); ++i) {
    lattice[i].contact_z_mm = found[i].contact_z_mm;
    lattice[i].contact_sigma_mm = found[i].contact_sigma_mm;
  }
  const double started_s = elapsed_s(rig.clock);
  // The devices' own waits (a move, an average of readings) end on the same request. Left set
  // afterwards, as a caller's session sets the same one (and there is no asking the devices
  // for the one they had).
  rig.stage.set_stop_request(stop);
  rig.robot.set_stop_request(stop);
  if (rig::detail::stop_requested(stop)) return interrupted();
  if (auto s = rig.robot.set_configuration(psi); !s) {
    if (s.error().kind == devices::DeviceErrorKind::kInterrupted) return interrupted();
    return s.error();
  }
  ScanConfig stroked = config;
  stroked.probe.curve_lead_mm = std::max(config.probe.curve_lead_mm, kRegistrationLeadMm);
  ProbeCycle cycle(stroked, rig, psi);
  cycle.set_stop_request(stop);
  // A device failure mid-lattice: retract where the stage still answers, report the failure.
  const auto failed = [&](const devices::DeviceError& e) -> devices::Expected<SurfaceRegistration> {
    if (e.kind == devices::DeviceErrorKind::kInterrupted && rig::detail::stop_requested(stop)) {
      (void)cycle.retract();  // best effort: the stop is what the caller must hear about
      return interrupted();
    }
    (void)cycle.retract();  // best effort: the original failure is the one reported
    return e;
  };

  const double radius_mm = kPredictionRadiusSteps * options.registration_step_mm;
  const bool fitted = config.probe.method == ProbeMethod::kCurve;
  const std::size_t first = found.size();
  for (std::size_t i = first; i < lattice.size(); ++i) {
    if (rig::detail::stop_requested(stop)) {
      if (auto st = cycle.retract(); !st) return failed(st.error());
      return interrupted();
    }
    LatticeContact& c = lattice[i];
    const bool row_start = i == 0 || lattice[i - 1].iy != c.iy;
    const std::optional<double> predicted = predicted_contact(
        std::span<const LatticeContact>(lattice.data(), i), c.stage_x_mm, c.stage_y_mm, radius_mm);
    // A resumed search tares where it starts, as a first point does: the baseline of the run
    // that stored the rest went with its process.
    const bool tare =
        tare_at(config.tare.policy, i, row_start) || (i == first && config.tare.policy != TarePolicy::kNever);
    if (fitted) {
      auto fitted_here = cycle.fitted_contact(c.stage_x_mm, c.stage_y_mm, tare, predicted);
      if (!fitted_here) return failed(fitted_here.error());
      c.contact_z_mm = fitted_here->contact_z_mm;
      if (c.contact_z_mm) c.contact_sigma_mm = fitted_here->contact_sigma_mm;
      c.too_noisy = (fitted_here->flags & storage::sample_flags::kTooNoisy) != 0;
    } else {
      auto found_here = cycle.find_contact(c.stage_x_mm, c.stage_y_mm, tare, predicted);
      if (!found_here) return failed(found_here.error());
      c.contact_z_mm = *found_here;
    }
    if (on_contact) {
      try {
        on_contact(i, c);
      } catch (...) {
        (void)cycle.retract();  // best effort: the hook's failure (storage) is the one to report
        throw;
      }
    }
  }
  if (auto st = cycle.retract(); !st) return failed(st.error());
  if (rig::detail::stop_requested(stop)) return interrupted();

  SurfaceRegistration r = fit_registration(std::move(lattice), config.probe.search_range_mm);
  r.elapsed_s = elapsed_s(rig.clock) - started_s;
  r.searched = static_cast<int>(r.lattice.size() - first);
  return r;
}

}  // namespace palp::scan

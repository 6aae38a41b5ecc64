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
#include <Eigen/Dense>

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

// A plane through the contacts found near (x, y) and how far off it may be there, or nothing
// when fewer than 3 off one line.
struct Prediction {
  double z_mm = 0.0;
  double margin_mm = 0.0;  // kPredictionSigmas standard errors of the plane at (x, y)
};
// The stroke starts and ends this many of the prediction's standard errors further out: a plane
// through the scouts, 5 mm apart, is 0.24 mm uncertain 40 mm away on 90 kPa silicone.
constexpr double kPredictionSigmas = 3.0;
// The largest margin a prediction is given: the lateral move goes that much higher (a stroke
// around a prediction with a margin over 0.6 mm is a search instead, probe_cycle.cpp).
constexpr double kMaxPredictionMarginMm = 3.0;
// A contact without a stated sigma (a threshold crossing) scatters about this much.
constexpr double kUnstatedSigmaMm = 0.03;

std::optional<Prediction> predicted_contact(std::span<const LatticeContact> done, double x_mm, double y_mm,
                                            double radius_mm) {
  std::vector<const LatticeContact*> near;
  for (const auto& c : done) {
    if (!c.contact_z_mm) continue;
    if (std::hypot(c.stage_x_mm - x_mm, c.stage_y_mm - y_mm) <= radius_mm) near.push_back(&c);
  }
  if (near.size() < 3) return std::nullopt;
  // z = a + b (x - x0) + c (y - y0) about the point itself: the intercept's variance is the
  // prediction's.
  Eigen::MatrixXd A(static_cast<Eigen::Index>(near.size()), 3);
  Eigen::VectorXd z(static_cast<Eigen::Index>(near.size()));
  std::vector<double> sigmas;
  for (std::size_t i = 0; i < near.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    A(k, 0) = 1.0;
    A(k, 1) = near[i]->stage_x_mm - x_mm;
    A(k, 2) = near[i]->stage_y_mm - y_mm;
    z(k) = *near[i]->contact_z_mm;
    sigmas.push_back(near[i]->contact_sigma_mm.value_or(kUnstatedSigmaMm));
  }
  const Eigen::Matrix3d normal = A.transpose() * A;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
  // On one line: no slope across it, no prediction.
  if (lu.rank() < 3 || lu.rcond() < 1e-12) return std::nullopt;
  const Eigen::Vector3d coef = lu.solve(A.transpose() * z);
  std::nth_element(sigmas.begin(), sigmas.begin() + static_cast<std::ptrdiff_t>(sigmas.size() / 2),
                   sigmas.end());
  // The contacts' own scatter, or the plane's misfit to them where the surface bends.
  double sigma_mm = sigmas[sigmas.size() / 2];
  if (near.size() > 3) {
    const double misfit_mm = std::sqrt((A * coef - z).squaredNorm() / static_cast<double>(near.size() - 3));
    sigma_mm = std::max(sigma_mm, misfit_mm);
  }
  const double standard_error_mm = sigma_mm * std::sqrt(std::max(0.0, lu.inverse()(0, 0)));
  return Prediction{coef(0), std::min(kPredictionSigmas * standard_error_mm, kMaxPredictionMarginMm)};
}

// After a coarse lattice whose contacts lie off a plane (a curved sample), the smooth surface
// through all the contacts so far: a plane through the nearest ones misses a bend by millimetres
// (a 40 mm cylinder rises 2.2 mm from its edge to 4.7 mm off its crest, 9.3 mm in). Its margin
// adds half of what it and that plane disagree by, the bend it models.
std::optional<Prediction> curved_prediction(std::span<const LatticeContact> done, double x_mm, double y_mm,
                                            double radius_mm) {
  std::vector<field::SurfacePoint> points;
  for (const auto& c : done) {
    if (c.contact_z_mm) points.push_back({c.stage_x_mm, c.stage_y_mm, *c.contact_z_mm});
  }
  const std::optional<Prediction> plane = predicted_contact(done, x_mm, y_mm, radius_mm);
  if (points.size() < 3) return plane;
  const double z_mm = field::FittedSurface::fit(points).height_mm(x_mm, y_mm);
  const double plane_margin_mm = plane ? plane->margin_mm : kMaxPredictionMarginMm;
  const double bend_mm = plane ? std::abs(z_mm - plane->z_mm) : kMaxPredictionMarginMm;
  return Prediction{z_mm, std::min(plane_margin_mm + 0.5 * bend_mm, kMaxPredictionMarginMm)};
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

LatticeContact with_stage_xy(LatticeContact c, const CalibrationConfig& calibration) {
  const Array2 stage = stage_xy_mm(calibration, c.x_mm, c.y_mm);
  c.stage_x_mm = stage[0];
  c.stage_y_mm = stage[1];
  return c;
}

// Node (ix, iy) of a lattice of nx x ny equal intervals over the region, on serpentine run `run`.
LatticeContact lattice_node(const RegionConfig& region, const CalibrationConfig& calibration, int nx, int ny,
                            int ix, int iy, int run) {
  LatticeContact c;
  c.ix = ix;
  c.iy = iy;
  c.run = run;
  // The far edge exactly, not origin + n * (size / n) with its rounding.
  c.x_mm = ix == nx ? region.origin_mm[0] + region.size_mm[0]
                    : region.origin_mm[0] + ix * (region.size_mm[0] / nx);
  c.y_mm = iy == ny ? region.origin_mm[1] + region.size_mm[1]
                    : region.origin_mm[1] + iy * (region.size_mm[1] / ny);
  return with_stage_xy(c, calibration);
}

// The whole lattice of nx x ny intervals over the region, serpentine along x.
std::vector<LatticeContact> lattice_with(const RegionConfig& region, const CalibrationConfig& calibration,
                                         int nx, int ny) {
  std::vector<LatticeContact> lattice;
  lattice.reserve(static_cast<std::size_t>(nx + 1) * static_cast<std::size_t>(ny + 1));
  for (int iy = 0; iy <= ny; ++iy) {
    for (int k = 0; k <= nx; ++k)
      lattice.push_back(lattice_node(region, calibration, nx, ny, iy % 2 == 0 ? k : nx - k, iy, iy));
  }
  return lattice;
}

// The full lattice's points that the coarse one has not searched, after it, in their order (a
// run of their own each, after the coarse runs).
void append_rest(std::vector<LatticeContact>& points, const std::vector<LatticeContact>& full) {
  constexpr double kSameMm = 1e-6;
  const std::size_t coarse = points.size();
  const int runs = coarse == 0 ? 0 : points.back().run + 1;
  for (LatticeContact c : full) {
    const bool searched = std::any_of(points.begin(), points.begin() + static_cast<std::ptrdiff_t>(coarse),
                                      [&](const LatticeContact& p) {
                                        return std::abs(p.stage_x_mm - c.stage_x_mm) < kSameMm &&
                                               std::abs(p.stage_y_mm - c.stage_y_mm) < kSameMm;
                                      });
    if (searched) continue;
    c.run += runs;
    points.push_back(c);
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
  if (!(plane_tolerance_mm > 0.0 && std::isfinite(plane_tolerance_mm))) {
    throw std::invalid_argument(
        fmt::format("continuous.max_depth_error_mm = {}: must be positive", plane_tolerance_mm));
  }
  if (!(contact_sigma_mm >= 0.0 && std::isfinite(contact_sigma_mm))) {
    throw std::invalid_argument(fmt::format(
        "continuous.registration_contact_sigma_mm = {}: must be zero or positive", contact_sigma_mm));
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
  return lattice_with(region, calibration,
                      registration_intervals(region.size_mm[0], options.registration_step_mm),
                      registration_intervals(region.size_mm[1], options.registration_step_mm));
}

std::vector<LatticeContact> coarse_lattice(const RegionConfig& region, const CalibrationConfig& calibration,
                                           const SurfaceRegistrationOptions& options) {
  std::vector<LatticeContact> full = registration_lattice(region, calibration, options);
  const int nx = registration_intervals(region.size_mm[0], options.registration_step_mm);
  const int ny = registration_intervals(region.size_mm[1], options.registration_step_mm);
  // A region less than two steps across along an axis has no bend to see along it (and no room
  // for the scouts): its full lattice is as coarse.
  if (options.mode == RegistrationMode::kLattice || nx < 2 || ny < 2) return full;
  const double coarse_step_mm = kCoarseFactor * options.registration_step_mm;
  const int cx = std::min(nx, std::max(2, registration_intervals(region.size_mm[0], coarse_step_mm)));
  const int cy = std::min(ny, std::max(2, registration_intervals(region.size_mm[1], coarse_step_mm)));
  if (cx == nx && cy == ny) return full;
  // Two adjacent edges of the coarse lattice and the corner opposite them (header comment), so
  // that the path ends at the region's origin, where the first line starts (planned_lines).
  const auto node = [&](int ix, int iy, int run) {
    return lattice_node(region, calibration, cx, cy, ix, iy, run);
  };
  std::vector<LatticeContact> coarse;
  coarse.push_back(node(cx, 0, 0));
  // The two scouts: kScoutMm from the first point along the first edge, then as far across
  // (inside the region: the first point is a corner of it).
  LatticeContact s1 = coarse.front();
  s1.y_mm += kScoutMm;
  LatticeContact s2 = s1;
  s2.x_mm -= kScoutMm;
  coarse.push_back(with_stage_xy(s1, calibration));
  coarse.push_back(with_stage_xy(s2, calibration));
  for (int iy = 1; iy <= cy; ++iy) coarse.push_back(node(cx, iy, 0));
  for (int ix = cx - 1; ix >= 0; --ix) coarse.push_back(node(ix, cy, 1));
  coarse.push_back(node(0, 0, 2));
  return coarse;
}

PlaneCheck check_plane(std::span<const LatticeContact> coarse, double tolerance_mm) {
  PlaneCheck check;
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < coarse.size(); ++i) {
    // A curve too noisy to fit touched the surface: it tells nothing of the plane, and no more.
    if (coarse[i].too_noisy) continue;
    if (coarse[i].no_contact()) return check;  // a hole, an edge off the sample: not one plane
    used.push_back(i);
  }
  check.contacts = static_cast<int>(used.size());
  if (used.size() < 4) return check;  // 3 points lie on a plane whatever the surface
  const auto tolerance = [&](std::size_t i) {
    return std::max(tolerance_mm, 3.0 * coarse[i].contact_sigma_mm.value_or(0.0));
  };
  const auto plane_through = [&](const std::vector<std::size_t>& which) {
    std::vector<field::SurfacePoint> points;
    points.reserve(which.size());
    for (const std::size_t i : which)
      points.push_back({coarse[i].stage_x_mm, coarse[i].stage_y_mm, *coarse[i].contact_z_mm});
    return field::FittedSurface::fit(points, {.min_spline_points = std::numeric_limits<int>::max()});
  };
  const auto residual = [&](const field::FittedSurface& plane, std::size_t i) {
    return *coarse[i].contact_z_mm - plane.height_mm(coarse[i].stage_x_mm, coarse[i].stage_y_mm);
  };
  const auto worst_of = [&](const field::FittedSurface& plane, const std::vector<std::size_t>& which,
                            double* max_mm) {
    std::size_t worst = which.front();
    double worst_ratio = -1.0;
    *max_mm = 0.0;
    for (const std::size_t i : which) {
      const double r = std::abs(residual(plane, i));
      *max_mm = std::max(*max_mm, r);
      if (r / tolerance(i) > worst_ratio) {
        worst_ratio = r / tolerance(i);
        worst = i;
      }
    }
    return std::pair{worst, worst_ratio};
  };
  const field::FittedSurface all = plane_through(used);
  const auto [worst, ratio] = worst_of(all, used, &check.max_residual_mm);
  if (ratio <= 1.0) {
    check.on_plane = true;
    return check;
  }
  // One contact off the plane of at least 5 others that lie on it (header comment).
  constexpr std::size_t kMinOthers = 5;
  if (used.size() - 1 < kMinOthers) return check;
  std::vector<std::size_t> others;
  for (const std::size_t i : used) {
    if (i != worst) others.push_back(i);
  }
  const field::FittedSurface plane = plane_through(others);
  double others_max_mm = 0.0;
  const auto [worst_other, other_ratio] = worst_of(plane, others, &others_max_mm);
  (void)worst_other;
  if (other_ratio > 1.0) return check;
  check.on_plane = true;
  check.left_out = worst;
  check.left_out_mm = residual(plane, worst);
  check.max_residual_mm = others_max_mm;
  return check;
}

namespace {

// The coarse lattice's size where an adaptive registration searches one first (coarser than the
// full lattice); nothing where it searches the full one.
std::optional<std::size_t> coarse_size(const RegionConfig& region, const CalibrationConfig& calibration,
                                       const SurfaceRegistrationOptions& options) {
  const std::size_t coarse = coarse_lattice(region, calibration, options).size();
  if (coarse < registration_lattice(region, calibration, options).size()) return coarse;
  return std::nullopt;
}

}  // namespace

std::vector<LatticeContact> registration_points(const RegionConfig& region,
                                                const CalibrationConfig& calibration,
                                                const SurfaceRegistrationOptions& options,
                                                std::span<const LatticeContact> found) {
  std::vector<LatticeContact> points = coarse_lattice(region, calibration, options);
  const std::size_t coarse = points.size();
  std::vector<LatticeContact> full = registration_lattice(region, calibration, options);
  if (coarse == full.size() || found.size() < coarse) return points;
  if (check_plane(found.first(coarse), options.plane_tolerance_mm).on_plane) return points;
  append_rest(points, full);
  return points;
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

SurfaceRegistration fit_registration(std::vector<LatticeContact> lattice, double search_range_mm,
                                     const RegionConfig* region, const CalibrationConfig* calibration,
                                     const SurfaceRegistrationOptions* options) {
  std::optional<PlaneCheck> coarse;
  if (region && calibration && options) {
    const std::optional<std::size_t> n = coarse_size(*region, *calibration, *options);
    if (n && lattice.size() >= *n)
      coarse = check_plane(std::span<const LatticeContact>(lattice).first(*n), options->plane_tolerance_mm);
  }
  std::vector<field::SurfacePoint> points;
  std::string misses;
  int missed = 0;
  for (std::size_t i = 0; i < lattice.size(); ++i) {
    const LatticeContact& c = lattice[i];
    if (c.contact_z_mm) {
      if (!(coarse && coarse->on_plane && coarse->left_out == i))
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
  field::SurfaceFitOptions fit_options;
  if (coarse && coarse->on_plane) fit_options.min_spline_points = std::numeric_limits<int>::max();
  field::FittedSurface surface = field::FittedSurface::fit(points, fit_options);
  SurfaceRegistration r{std::move(lattice), std::move(surface), coarse, 0.0, 0};
  return r;
}

devices::Expected<SurfaceRegistration> register_surface(const ScanConfig& config, rig::Rig rig,
                                                        const core::Configuration& psi,
                                                        const SurfaceRegistrationOptions& options,
                                                        const std::atomic<bool>* stop,
                                                        std::span<const LatticeContact> found,
                                                        const ContactFound& on_contact) {
  std::vector<LatticeContact> lattice =
      registration_points(config.region, config.calibration, options, found);
  const std::optional<std::size_t> coarse_n = coarse_size(config.region, config.calibration, options);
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
  // The tighter of the probe's contact target and the registration's (0: none).
  const double probe_target = config.probe.curve_contact_sigma_mm;
  stroked.probe.curve_contact_sigma_mm = probe_target > 0.0 && options.contact_sigma_mm > 0.0
                                             ? std::min(probe_target, options.contact_sigma_mm)
                                             : std::max(probe_target, options.contact_sigma_mm);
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

  // The coarse lattice's points lie kCoarseFactor steps apart (or more): its predictions reach
  // as far.
  const double step_mm = options.registration_step_mm;
  const bool fitted = config.probe.method == ProbeMethod::kCurve;
  const std::size_t first = found.size();
  for (std::size_t i = first; i < lattice.size(); ++i) {
    if (rig::detail::stop_requested(stop)) {
      if (auto st = cycle.retract(); !st) return failed(st.error());
      return interrupted();
    }
    const bool in_coarse = coarse_n && i < *coarse_n;
    const double radius_mm = kPredictionRadiusSteps * (in_coarse ? kCoarseFactor * step_mm : step_mm);
    LatticeContact& c = lattice[i];
    const bool row_start = i == 0 || lattice[i - 1].run != c.run;
    const std::span<const LatticeContact> done(lattice.data(), i);
    const bool dense_after_coarse = coarse_n && i >= *coarse_n;
    const std::optional<Prediction> prediction =
        dense_after_coarse ? curved_prediction(done, c.stage_x_mm, c.stage_y_mm, radius_mm)
                           : predicted_contact(done, c.stage_x_mm, c.stage_y_mm, radius_mm);
    const std::optional<double> predicted =
        prediction ? std::optional<double>(prediction->z_mm) : std::optional<double>();
    // A resumed search tares where it starts, as a first point does: the baseline of the run
    // that stored the rest went with its process.
    const bool tare =
        tare_at(config.tare.policy, i, row_start) || (i == first && config.tare.policy != TarePolicy::kNever);
    if (fitted) {
      auto fitted_here = cycle.fitted_contact(c.stage_x_mm, c.stage_y_mm, tare, predicted,
                                              prediction ? prediction->margin_mm : 0.0);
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
    // The coarse lattice searched and its contacts off one plane: the rest of the full one.
    if (coarse_n && i + 1 == *coarse_n &&
        !check_plane(std::span<const LatticeContact>(lattice).first(*coarse_n), options.plane_tolerance_mm)
             .on_plane) {
      append_rest(lattice, registration_lattice(config.region, config.calibration, options));
    }
  }
  if (auto st = cycle.retract(); !st) return failed(st.error());
  if (rig::detail::stop_requested(stop)) return interrupted();

  SurfaceRegistration r = fit_registration(std::move(lattice), config.probe.search_range_mm, &config.region,
                                           &config.calibration, &options);
  r.elapsed_s = elapsed_s(rig.clock) - started_s;
  r.searched = static_cast<int>(r.lattice.size() - first);
  return r;
}

}  // namespace palp::scan

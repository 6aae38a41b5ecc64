#pragma once
// The sample's surface before sliding over it: contacts on a lattice over the scan region, and a
// smooth surface (FittedSurface: a plane for few points, a thin-plate spline otherwise) through
// their heights in the stage frame S. Lattice points that find no contact within
// probe.search_range_mm (off the sample, a hole) are flagged and left out of the fit.
//
// The lattice spans the whole region, edges included: along each axis ceil(size / step)
// intervals of equal length (at most the step), so a size that is no multiple of the step
// gets a slightly finer lattice rather than a gap at the far edge.
//
// continuous.registration = "adaptive" (the default) searches a coarse lattice first: along
// each axis ceil(size / (kCoarseFactor * step)) intervals, at least 2 (three points see a
// curvature; two do not), never more than the full lattice has. Of it, the points on two
// adjacent edges and the corner opposite them: three along each axis see a bend along it, the
// four corners a twist, and the path (from the far corner of x along its edge, back along the
// far edge of y, to the origin) ends where the first line starts. Two scouts kScoutMm from the
// first point come next (kScoutMm). When those contacts lie on one plane, each within
// continuous.max_depth_error_mm of it or within 3 of its own stated sigmas, the plane is the
// surface and the full lattice is not searched: the paper phantom registers on 8 contacts
// instead of 36, in 28 s instead of 76 s. One contact may lie off a plane that all the others
// lie on (at least 5 of them): it is left out of the plane and named. A stiff inclusion under a
// shallow layer makes the force rise faster than the layer alone, and the fitted contact lies
// deeper than the surface (0.05 mm over the paper phantom's middle ball); a surface bent there
// would slide the lines deeper over the ball. A curved or wavy sample lies off any plane at more
// than one point: the rest of the full lattice is searched (the coincident points are not
// searched twice) and the smooth surface goes through all the contacts. A bump between the
// coarse points is not seen.
//
// What the adaptive registration costs is the lines' depth, and so the continuous modulus
// (dE / E = 1.5 dz / depth): the plane's offset is known to the contacts' scatter over the
// square root of their number, 0.007 mm from 8 contacts of 0.02 mm on 90 kPa, 2 % of E (five
// seeds of the uniform phantom: median E 91.6 +- 2.0 kPa of 90; with "lattice", 36 contacts,
// 90.4 +- 0.9 kPa in 179 s instead of 120 s). Locations do not depend on it. "lattice" searches
// the full lattice whatever the sample: for moduli to 1 %, and for samples with bumps.
//
// With probe.method = "curve" each contact is fitted to a force-indentation curve
// (ProbeCycle::fitted_contact: the raster probe's own stroke and fit), so the surface is the
// untouched one and the lines slide probe.depth_mm below it. A point whose curve is refused
// (no_contact, too_noisy) is flagged and left out of the fit like a point without contact, not
// replaced by its threshold crossing, which lies deeper by the pre-indent (0.2-0.55 mm on
// silicone) and would bend the surface there. A coarse point without a contact makes the
// adaptive registration search the full lattice.
//
// With probe.method = "threshold" contact is the threshold search's (ProbeCycle::find_contact,
// no indentation): the stage Z where the sensed normal force crosses probe.contact_threshold_g,
// a little past the untouched surface on soft tissue (the same offset everywhere on a uniform
// sample, so slopes and relative heights are the surface's).
//
// Each stroke goes around a prediction of its contact, a plane through the contacts already
// found within 2.5 lattice steps (of the coarse lattice while it is searched; when there are 3
// not on one line), or after a coarse lattice off a plane the smooth surface through all the
// contacts so far; else around the last contact. It starts and ends three of the prediction's
// standard errors further out (the contacts' scatter, or the plane's misfit to them where that is
// larger), and the lateral move goes as much higher, at probe.clearance_mm below the prediction:
// on a tilted sample the height changes more from one coarse lattice point to the next than the
// clearance, and a lateral move at the last contact's clearance would drag the tip through the
// sample. A prediction less sure than 0.6 mm is searched from instead (probe_cycle.hpp).
//
// Options as they will be read from the scan config:
// | key                              | default    | unit | meaning |
// |----------------------------------|------------|------|---------|
// | continuous.registration_step_mm  | 10         | mm   | largest lattice spacing along x and y, [0.5, 200]; at most kMaxRegistrationPoints points over the region |
// | continuous.registration          | "adaptive" |      | "adaptive" (coarse lattice first, the full one only off a plane) or "lattice" (the full lattice) |
// | continuous.max_depth_error_mm    | 0.05       | mm   | how far a coarse contact may lie from the plane |

#include <array>
#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/mapping/field/surface_fit.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/registration_lattice.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"

namespace palp::scan {

// The coarse lattice's spacing, in registration steps: 40 mm at the default 10 mm, three points
// along the paper phantom's 80 mm.
inline constexpr double kCoarseFactor = 4.0;
// The coarse lattice's two scouts lie this far from its first point, one along its first run,
// one across from there: the contacts so far say nothing of the slope before them, and 5 mm
// keeps a sample tilted by up to 11 degrees within probe.clearance_mm (1 mm) of the last contact
// during the lateral move. After them a plane through three contacts predicts every point, 40 mm
// moves included (an 8 degree tilt is 5.6 mm over 40 mm).
inline constexpr double kScoutMm = 5.0;

enum class RegistrationMode { kAdaptive, kLattice };

struct SurfaceRegistrationOptions {
  double registration_step_mm = 10.0;                   // continuous.registration_step_mm
  RegistrationMode mode = RegistrationMode::kAdaptive;  // continuous.registration
  double plane_tolerance_mm = 0.05;                     // continuous.max_depth_error_mm
  // continuous.registration_contact_sigma_mm: the strokes slow until their contacts are known to
  // this (stroke_feed.hpp). On 90 kPa silicone they are at the default feed (0.023 mm); on
  // 30 kPa with 1.5 times the paper's noise the plane through contacts of 0.06 mm put the lines'
  // depth off enough to lose 1 mm deep balls.
  double contact_sigma_mm = 0.03;
  // Throws std::invalid_argument naming continuous.registration_step_mm or
  // continuous.max_depth_error_mm and its value.
  void validate() const;
};

// One lattice point, as searched.
struct LatticeContact {
  int ix = 0;
  int iy = 0;
  double x_mm = 0.0;  // region coordinates (sample coordinates with a registration)
  double y_mm = 0.0;
  double stage_x_mm = 0.0;  // where the stage went for it
  double stage_y_mm = 0.0;
  std::optional<double> contact_z_mm;      // stage Z at contact; empty: no contact (flagged)
  std::optional<double> contact_sigma_mm;  // a fitted contact's standard uncertainty
  bool too_noisy = false;                  // its curve showed contact but was too noisy to fit
  int run = 0;  // the serpentine's row (or column) it lies on: where tare.policy = "every_row" tares
  [[nodiscard]] bool no_contact() const { return !contact_z_mm; }
};

// Whether an adaptive registration's coarse contacts lie on one plane (header comment).
struct PlaneCheck {
  bool on_plane = false;
  std::optional<std::size_t> left_out;  // the one contact off the plane the others lie on
  double left_out_mm = 0.0;             // its height above (-) or below (+) that plane, stage Z
  double max_residual_mm = 0.0;         // of the contacts the plane goes through
  int contacts = 0;                     // the coarse lattice's contacts
};

struct SurfaceRegistration {
  std::vector<LatticeContact> lattice;  // in the order searched
  field::FittedSurface surface;         // z(stage x, stage y) in S, through the contacts
  // An adaptive registration's coarse check (once its coarse lattice is searched); on_plane:
  // the surface is that plane and the lattice is the coarse one.
  std::optional<PlaneCheck> coarse;
  double elapsed_s = 0.0;  // rig clock time of the whole procedure
  int searched = 0;        // lattice points searched by this run (the rest were stored)
  [[nodiscard]] int contacts() const;
};

// Fewer than 3 lattice points found contact: there is no surface to fit (the region misses
// the sample, or the search range is too short). The tip is retracted.
class SurfaceRegistrationFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The full lattice of `region` in serpentine order (even rows along +x, odd rows along -x).
// Throws std::invalid_argument for invalid options, and for a lattice of more than
// kMaxRegistrationPoints points (naming continuous.registration_step_mm and the count).
std::vector<LatticeContact> registration_lattice(const RegionConfig& region,
                                                 const CalibrationConfig& calibration,
                                                 const SurfaceRegistrationOptions& options);
// The lattice an adaptive registration searches first (header comment); the full lattice with
// mode "lattice", or when the full one is no finer.
std::vector<LatticeContact> coarse_lattice(const RegionConfig& region, const CalibrationConfig& calibration,
                                           const SurfaceRegistrationOptions& options);
// The coarse contacts' plane check (header comment), with `tolerance_mm` for every contact
// (or 3 of its sigmas, if more). Not on a plane: a contact missing, fewer than 4, or off it.
PlaneCheck check_plane(std::span<const LatticeContact> coarse, double tolerance_mm);
// The points a registration searches, in order, given the first ones `found` as an earlier
// run stored them: the coarse lattice, then, once its contacts are found and are not on one
// plane, the rest of the full lattice. Throws as registration_lattice does.
std::vector<LatticeContact> registration_points(const RegionConfig& region,
                                                const CalibrationConfig& calibration,
                                                const SurfaceRegistrationOptions& options,
                                                std::span<const LatticeContact> found);

// Runs the procedure over config.region with the robot at `psi` (set here), with `stop` set as
// the stage's and the robot's stop request (and left set: it must outlive them). Tares as
// config.tare.policy says (every_point: each point; every_row: each lattice row; once: the
// first point). The stop request ends it retracted with DeviceErrorKind::kInterrupted and
// nothing fitted; device failures come back as the error (the stage retracted first where it
// still answers). Throws SurfaceRegistrationFailed when fewer than 3 points found contact,
// std::invalid_argument for invalid options before any device moves.
//
// Resuming: `found` are the first lattice points as an earlier run searched them (in the
// lattice's order); they are not searched again and the search goes on from the next one
// (tared there unless tare.policy is "never": a new process has no baseline). A `found` that is no prefix
// of the lattice throws std::invalid_argument before any device moves. `on_contact` is told
// each point as soon as its search ends (its index in the lattice), before the next search
// starts: the caller stores it there. An exception from it ends the registration retracted and
// reaches the caller.
using ContactFound = std::function<void(std::size_t index, const LatticeContact& contact)>;
devices::Expected<SurfaceRegistration> register_surface(const ScanConfig& config, rig::Rig rig,
                                                        const core::Configuration& psi,
                                                        const SurfaceRegistrationOptions& options,
                                                        const std::atomic<bool>* stop,
                                                        std::span<const LatticeContact> found = {},
                                                        const ContactFound& on_contact = {});

// A lattice point's stored form (its index in the lattice's order), and a scan's stored
// points back as the lattice's first points (a contact stored before schema version 9 has no
// sigma). lattice_of throws std::invalid_argument for rows with a gap in their order.
storage::SurfaceContactRecord contact_record(std::size_t index, const LatticeContact& c);
std::vector<LatticeContact> lattice_of(const std::vector<storage::SurfaceContactRecord>& records);

// How closely the registered surface is known, as the scan's events and `palpate show --json`
// report it. The residual is the contacts' to the fitted surface (the smoothing spline chosen
// by cross-validation, or the plane): on a smooth sample about the contacts' own scatter. The
// sigma is the stated uncertainty of the contacts fitted to curves (none for threshold
// crossings, nor for contacts stored without one).
struct RegistrationAccuracy {
  int lattice_points = 0;
  int contacts = 0;
  double residual_rms_mm = 0.0;
  double residual_max_mm = 0.0;
  std::optional<double> contact_sigma_median_mm;
  std::optional<double> contact_sigma_max_mm;
};
RegistrationAccuracy registration_accuracy(const SurfaceRegistration& registration);

// The surface through a whole registration's contacts (a stored registration refitted: the fit is
// deterministic): the plane of an adaptive registration whose coarse contacts lie on one (less
// the one left out), else the smooth surface through all. Without options (a stored scan whose
// config this build cannot read) always the smooth surface. Throws SurfaceRegistrationFailed
// when fewer than 3 found contact.
SurfaceRegistration fit_registration(std::vector<LatticeContact> lattice, double search_range_mm,
                                     const RegionConfig* region = nullptr,
                                     const CalibrationConfig* calibration = nullptr,
                                     const SurfaceRegistrationOptions* options = nullptr);

}  // namespace palp::scan

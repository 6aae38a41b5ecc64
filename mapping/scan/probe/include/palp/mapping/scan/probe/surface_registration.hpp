#pragma once
// The sample's surface before sliding over it: a contact at each point of a coarse lattice over
// the scan region, in serpentine order, and a smooth surface (FittedSurface: a plane for few
// points, a thin-plate spline otherwise) through the contact heights in the stage frame S.
// Lattice points that find no contact within probe.search_range_mm (off the sample, a hole) are
// flagged and left out of the fit.
//
// The lattice spans the whole region, edges included: along each axis ceil(size / step)
// intervals of equal length (at most the step), so a size that is no multiple of the step
// gets a slightly finer lattice rather than a gap at the far edge.
//
// With probe.method = "curve" each contact is fitted to a force-indentation curve
// (ProbeCycle::fitted_contact: the raster probe's own stroke and fit), so the surface is the
// untouched one and the lines slide probe.depth_mm below it. A point whose curve is refused
// (no_contact, too_noisy) is flagged and left out of the fit like a point without contact, not
// replaced by its threshold crossing, which lies deeper by the pre-indent (0.2-0.55 mm on
// silicone) and would bend the surface there.
//
// With probe.method = "threshold" contact is the threshold search's (ProbeCycle::find_contact,
// no indentation): the stage Z where the sensed normal force crosses probe.contact_threshold_g,
// a little past the untouched surface on soft tissue (the same offset everywhere on a uniform
// sample, so slopes and relative heights are the surface's).
//
// Each search starts just below a prediction of its contact, a plane through the contacts
// already found within 2.5 lattice steps (when there are 3 not on one line), and travels
// laterally at probe.clearance_mm below it: on a tilted sample the height changes more from
// one coarse lattice point to the next than the clearance, and a lateral move at the last
// contact's clearance would drag the tip through the sample.
//
// Options as they will be read from the scan config:
// | key                              | default | unit | meaning |
// |----------------------------------|---------|------|---------|
// | continuous.registration_step_mm  | 10      | mm   | largest lattice spacing along x and y, [0.5, 200]; at most kMaxRegistrationPoints points over the region |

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

struct SurfaceRegistrationOptions {
  double registration_step_mm = 10.0;  // continuous.registration_step_mm
  // Throws std::invalid_argument naming continuous.registration_step_mm and its value.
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
  [[nodiscard]] bool no_contact() const { return !contact_z_mm; }
};

struct SurfaceRegistration {
  std::vector<LatticeContact> lattice;  // in the order searched
  field::FittedSurface surface;         // z(stage x, stage y) in S, through the contacts
  double elapsed_s = 0.0;               // rig clock time of the whole procedure
  int searched = 0;                     // lattice points searched by this run (the rest were stored)
  [[nodiscard]] int contacts() const;
};

// Fewer than 3 lattice points found contact: there is no surface to fit (the region misses
// the sample, or the search range is too short). The tip is retracted.
class SurfaceRegistrationFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The lattice points of `region` in serpentine order (even rows along +x, odd rows along -x).
// Throws std::invalid_argument for invalid options, and for a lattice of more than
// kMaxRegistrationPoints points (naming continuous.registration_step_mm and the count).
std::vector<LatticeContact> registration_lattice(const RegionConfig& region,
                                                 const CalibrationConfig& calibration,
                                                 const SurfaceRegistrationOptions& options);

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

// The surface through a whole lattice's contacts (a stored registration refitted: the fit is
// deterministic). Throws SurfaceRegistrationFailed when fewer than 3 found contact.
SurfaceRegistration fit_registration(std::vector<LatticeContact> lattice, double search_range_mm);

}  // namespace palp::scan

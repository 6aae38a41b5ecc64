#pragma once
// A raster or adaptive scan's numbers read at the surface its fitted contacts lie on, not at
// each curve's own contact: when a scan's points are all probed (or it stops), the contacts
// fitted to its curves go through field::ContactSurface, and every point's normal force,
// stiffness and modulus are read again from its stored curve with its contact at that surface.
//
// Why: one curve's contact is uncertain by its noise (0.058 mm on 30 kPa silicone at the
// paper's noise), and over a hard inclusion it lies deep (0.06 to 0.11 mm over the paper
// phantom's balls), so "the force 0.5 mm past contact" was read 0.55 mm or more past the surface
// there, while a continuous scan slides 0.5 mm below a registered surface: the two strategies'
// peak moduli over the balls were 13 to 15 % apart. The scan's contacts together place its
// surface to 0.012 mm on 30 kPa (117 points), 0.004 mm on 90 kPa, and within 0.003 mm of the
// paper phantom's top over its balls; the peaks are then 9 to 11 % apart (the rest is the
// stroke's force over a ball against the sliding tip's at the same depth, measured at the true
// contact: 4.6 % above the simulator's static force and 3 % below it).
//
// Each sample keeps its curve's own contact (contact_z_mm, contact_sigma_mm); surface_z_mm and
// surface_sigma_mm say where its numbers were read. With the contact given, the modulus is the
// Hertz fit of the curve at that contact (core::fit_at_contact) and the stiffness the force at
// depth_mm past it (core::force_at_depth_n), the curve's press coordinate taken along the
// surface's normal (a stroke along it moves in Z by n_z of its length), the contact the curve's
// own moved along it by the difference of the two heights at the point.
//
// The surface goes through the fitted contacts of the points whose modulus is near the scan's
// median (kMaxSurfaceModulusRatio); every fitted point is read at it. It is not used (every
// sample keeps the numbers read at its own contact, and the result says why) when: the scan's
// contacts are not fitted (probe.method = "threshold"), fewer than kMinSurfaceContacts are
// fitted, or they scatter about the surface by more than
// kMaxScatterRatio times their own stated uncertainty (the median of contact_sigma_mm): a
// sample whose surface is not one smooth sheet (a step, a groove) keeps its curves' contacts.
// A sample whose curve does not reach depth_mm past the surface, or whose fit at it is refused,
// keeps its own numbers too (counted in `unread`).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

inline constexpr int kMinSurfaceContacts = 12;
// A contact over something harder than the sample around it lies deep (its cover thins and
// stiffens as it is pressed, and a Hertz fit takes that for a later contact), so the surface goes
// only through the contacts of points whose own modulus is at most this many times the scan's
// median: over the paper phantom's balls (5 to 6 times the background) 0.06 to 0.11 mm deep,
// which with the balls in one row a polynomial follows as a trough along it.
inline constexpr double kMaxSurfaceModulusRatio = 1.5;
// The contacts' robust scatter about a held surface, over their median stated uncertainty: 1.0
// to 1.3 on the uniform, tilted and paper phantoms (the stated sigma is the curve's noise; the
// rest is the phantoms' own modulus variation and friction on the first strokes).
inline constexpr double kMaxScatterRatio = 2.0;

struct StiffnessSurface {
  bool held = false;              // the numbers were read at the surface
  std::string reason;             // why not, when not held
  int contacts = 0;               // fitted contacts the surface went through
  int inclusion_contacts = 0;     // fitted contacts left out for their modulus (kMaxSurfaceModulusRatio)
  int degree = 0;                 // the polynomial's degree
  int outliers = 0;               // contacts the robust fit left out
  double scatter_mm = 0.0;        // their robust scatter about it
  double contact_sigma_mm = 0.0;  // the median stated uncertainty of one contact
  int read = 0;                   // samples read at the surface
  int unread = 0;                 // fitted samples that kept their own numbers (see above)
  std::vector<storage::SampleRecord> updated;  // the samples read at the surface, as stored
};

using CurveOf = std::function<std::vector<storage::CurveReadingRecord>(const storage::SampleRecord&)>;

// The surface through `samples`' fitted contacts and the samples read at it (`curve_of` gives a
// sample's stored curve). Pure: nothing is stored.
StiffnessSurface read_at_surface(const ScanConfig& config, const std::vector<storage::SampleRecord>& samples,
                                 const CurveOf& curve_of);

// read_at_surface over the scan's stored samples, its updated samples stored in one transaction
// (Repository::update_sample_readings). A continuous scan has no surface of this kind (its lines
// slide below its registration) and is returned not held.
StiffnessSurface store_surface_readings(storage::Repository& repository, std::int64_t scan_id,
                                        const ScanConfig& config);

// Where a scan's numbers were read: "surface" (any sample read at the surface), "fit" (at each
// curve's fitted contact), "threshold" (at the threshold crossing: scans stored before curves).
std::string contact_kind(const std::vector<storage::SampleRecord>& samples);

// One line for the scan's event log: the surface, its degree, contacts, scatter, or why not.
std::string describe(const StiffnessSurface& surface);

}  // namespace palp::scan

#pragma once
// The contact point and Young's modulus of one force-indentation curve, fitted as AFM force
// mapping fits its curves: a constant baseline before contact, then the indentation law of
// indentation.hpp from the contact point on,
//
//   F(z) = b                               z <= z_c
//   F(z) = b + E g(z - z_c)                z >  z_c,   g = force_per_modulus_m2   (C)
//
// with z the press coordinate (the stage's Z: larger is deeper) and F the sensed normal force.
// For a given z_c, (C) is linear in (b, E), solved in closed form; the residual left is a
// function of z_c alone, minimised on a grid over the curve and refined by golden section.
// The threshold crossing that triggers a probe is only where the search stopped: on 90 kPa
// silicone 3 g lies 0.27 mm past the untouched surface, a depth the fit recovers.
//
// Not every curve holds a contact worth a number. Each refusal has its own status, and a
// refused curve gets no contact point, no modulus:
//   kNoContact    the curve never rises by min_rise_n over its baseline, or too few readings
//                 lie past the contact the fit finds;
//   kTooNoisy     the residual or the contact's uncertainty is too large for the numbers to mean
//                 anything (options below).
// A curve the probe cut short at the safety limit or a saturated load cell is flagged by the
// probe and never handed here.

#include <cstdint>
#include <span>

#include "palp/core/indentation.hpp"

namespace palp::core {

struct CurvePoint {
  double z_m = 0.0;      // press coordinate (stage Z), m
  double force_n = 0.0;  // sensed normal force, N
};

struct ContactFitOptions {
  // The rise over the baseline that counts as contact (the probe's trigger threshold), N.
  double min_rise_n = 0.03;
  // Fewest readings past the fitted contact point.
  int min_contact_readings = 6;
  // Refusals: the residual RMS over the square root of the readings past the contact (what the
  // curve's force is known to), over the fitted force at the deepest reading; and the contact
  // point's standard uncertainty, m. The residual alone would refuse a slow stroke's curve for
  // each reading's noise however many readings place its contact: on 30 kPa silicone with 1.5
  // times the paper's noise, curves whose contacts were known to 0.03 mm.
  double max_relative_rms = 0.25;
  double max_contact_sigma_m = 0.05e-3;
};

enum class ContactFitStatus : std::uint8_t { kFitted, kNoContact, kTooNoisy };
const char* to_string(ContactFitStatus status);

struct ContactFit {
  ContactFitStatus status = ContactFitStatus::kNoContact;
  double z_contact_m = 0.0;      // z_c of (C)
  double baseline_n = 0.0;       // b of (C)
  double modulus_pa = 0.0;       // E of (C)
  double rms_n = 0.0;            // residual RMS of (C), N
  double contact_sigma_m = 0.0;  // standard uncertainty of z_c, from the residual's curvature
  int contact_readings = 0;      // readings past z_c
  double max_depth_m = 0.0;      // deepest reading's z - z_c
  bool fitted() const { return status == ContactFitStatus::kFitted; }
};

// Fits (C) to `curve` (any order). Allocation-free. Throws std::invalid_argument for a sample
// that does not validate or a non-finite reading.
ContactFit fit_contact(std::span<const CurvePoint> curve, const IndentedSample& sample,
                       const ContactFitOptions& options = {});

// (C) with its contact point given instead of fitted: the baseline and the modulus of `curve`
// with z_c = `z_contact_m` (a contact the surface through a scan's fitted contacts places,
// stiffness_surface.hpp), solved in closed form as fit_contact solves them at each candidate.
// Refused as fit_contact refuses (kNoContact: the rise or the readings past z_c too few;
// kTooNoisy: the residual too large); contact_sigma_m is `contact_sigma_m` as given.
// Allocation-free. Throws std::invalid_argument as fit_contact does, and for a non-finite z_c.
ContactFit fit_at_contact(std::span<const CurvePoint> curve, const IndentedSample& sample, double z_contact_m,
                          double contact_sigma_m, const ContactFitOptions& options = {});

// The force over the baseline at exactly `depth_m` past the fitted contact, read off the
// measured curve (not the model): a quadratic least-squares fit of the readings within
// `half_window_m` of z_c + depth, evaluated there. NaN when the fit was refused, the curve
// does not reach that depth, or fewer than 3 readings lie in the window.
double force_at_depth_n(std::span<const CurvePoint> curve, const ContactFit& fit, double depth_m,
                        double half_window_m);

}  // namespace palp::core

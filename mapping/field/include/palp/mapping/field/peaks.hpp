#pragma once
// Stiffness peaks (candidate inclusions) of an interpolated map.
//
// Everything below is measured on the map smoothed at PeakOptions::smoothing_mm (which widens a
// bump of width s to sqrt(s^2 + smoothing^2) and lowers it accordingly); the reported stiffness is
// the unsmoothed map's value at the peak's location.
//
// Background: the median of the map, with a robust spread sigma = 1.4826 * MAD (the median
// absolute deviation, scaled to a standard deviation for Gaussian noise). A peak is a local maximum
// (8-neighbourhood) above median + k_mad * sigma whose prominence passes every threshold below.
//
// Prominence is measured by flooding the map from the top down over the samples above the
// background (union-find): a maximum's prominence is its height minus the highest level at which
// its region joins the region of a higher maximum, or minus the background level if it never
// does. For an isolated bump this is peak - background. The size of a peak is the connected region
// around it above peak - prominence / 2 (background + prominence / 2 for an isolated bump: the
// region at half height), kept above the saddle to any other reported peak (the strongest peak's
// prominence reaches down to the background, and its half level can lie below the saddle to a
// close neighbour), reported as area and equivalent diameter 2 sqrt(area / pi).
//
// The location is the centroid of that region, every sample counting alike: it depends on the
// region's outline at half height, on the steep flanks where noise moves it least, not on the
// shape of the top. A maximum or a quadratic fitted over the top wanders over a plateau (a thin
// layer over a large inclusion saturates the contact stiffness) and follows a top that slopes.
// The reported stiffness is the unsmoothed map's value at the location.
//
// Under a tilted surface the stiffness maximum over a buried ball sits above the ball's point
// nearest the surface, about R_ball * tan(tilt) off the ball's axis (0.4 mm for a 12.7 mm ball
// under 3.6 deg): the map reports where the tissue is stiff, not where the ball's centre is.

#include <vector>

#include "palp/mapping/field/scalar_field.hpp"

namespace palp::field {

struct PeakOptions {
  // Detection scale: peaks are sought in the map smoothed by a Gaussian of this standard
  // deviation (0: none). Probed maps are rough on the scale of the probe spacing (contact depth
  // quantisation, sensor noise, roughest over the stiff inclusions), and each bump of that
  // roughness would otherwise be a peak of its own.
  double smoothing_mm = 1.0;
  // Peaks must rise above median + background_k_mad * sigma_mad.
  double background_k_mad = 5.0;
  // Prominence thresholds, all must hold. Pure noise on a ~2000-point grid peaks near 4 sigma, so
  // 6 sigma leaves a margin. The relative one keeps a very smooth uniform phantom (tiny MAD) from
  // yielding peaks of its few-percent texture: inclusions are several times stiffer than the
  // background, hand-mixed silicone varies by a few percent.
  double min_prominence_k_mad = 6.0;      // prominence >= this * sigma_mad
  double min_prominence_fraction = 0.25;  // prominence >= this * |median|
  double min_prominence_n_per_mm = 0.0;   // absolute floor
  int max_peaks = 32;                     // strongest kept
  // A maximum on the map's outermost row or column is a ramp running out of the region (a
  // stiffness gradient, a tilted or thinning sample), not a bump: not reported.
  bool exclude_edge_peaks = true;

  // Throws palp::core::ConfigError naming the key for a negative or non-finite threshold.
  void validate() const;
};

struct Background {
  double median_n_per_mm = 0.0;
  double sigma_mad_n_per_mm = 0.0;  // 1.4826 * MAD
  double threshold_n_per_mm = 0.0;  // median + k * sigma
};

struct Peak {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double stiffness_n_per_mm = 0.0;
  double prominence_n_per_mm = 0.0;
  double area_mm2 = 0.0;
  double diameter_mm = 0.0;  // equivalent diameter of the half-prominence region
};

[[nodiscard]] Background estimate_background(const ScalarField& map, double k_mad);

// Peaks strongest (largest prominence) first. Throws std::invalid_argument for an empty or
// non-finite map.
[[nodiscard]] std::vector<Peak> find_peaks(const ScalarField& map, const PeakOptions& options = {});

}  // namespace palp::field

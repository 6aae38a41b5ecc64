#pragma once
// The feed of a curve's stroke, slowed until its fitted contact is known as well as asked
// (probe.curve_contact_sigma_mm). A stroke of a given length at feed f holds readings in
// proportion to 1 / f, so the contact's stated uncertainty grows about as sqrt(f): each fitted
// curve gives k = sigma / sqrt(f), and the next stroke runs at (target / k)^2, between
// probe.curve_min_feed_mm_per_min and probe.curve_feed_mm_per_min. The median k of the last
// kWindow curves keeps one unlucky curve from halving the next stroke's feed; because each k is
// measured at the feed it was stroked at, the feed settles where the stated uncertainty meets
// the target even where it falls slower than sqrt(f) (measured on 30 kPa silicone with the
// paper's noise: 0.058 mm at 70 mm/min, 0.030 at 12, 0.020 at 5, an exponent of 0.40).
//
// What a target costs depends on the sample: at 70 mm/min the contact is known to 0.011 mm on
// 200 kPa, 0.023 mm on 90 kPa and 0.058 mm on 30 kPa, so 0.02 mm costs a 90 kPa stroke about 1.3
// times its time and a 30 kPa one 14 times (5 mm/min). With no target (0) every stroke runs at
// the configured feed.

#include <array>
#include <cstddef>

namespace palp::scan {

class StrokeFeed {
 public:
  // Throws std::invalid_argument naming the value: feeds must be positive with min <= max, the
  // target not negative.
  StrokeFeed(double max_feed_mm_per_min, double min_feed_mm_per_min, double target_sigma_mm);

  // The next stroke's feed, mm/min.
  [[nodiscard]] double feed_mm_per_min() const { return feed_mm_per_min_; }
  // A fitted curve stroked at `feed_mm_per_min` stated its contact to `contact_sigma_mm`; a
  // non-finite or non-positive sigma is ignored.
  void add(double feed_mm_per_min, double contact_sigma_mm);

  static constexpr std::size_t kWindow = 5;

 private:
  double max_feed_mm_per_min_;
  double min_feed_mm_per_min_;
  double target_sigma_mm_;
  double feed_mm_per_min_;
  std::array<double, kWindow> k_{};  // sigma / sqrt(feed), mm / sqrt(mm/min)
  std::size_t count_ = 0;
};

}  // namespace palp::scan

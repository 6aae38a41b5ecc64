#include "palp/mapping/scan/probe/stroke_feed.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace palp::scan {

StrokeFeed::StrokeFeed(double max_feed_mm_per_min, double min_feed_mm_per_min, double target_sigma_mm)
    : max_feed_mm_per_min_(max_feed_mm_per_min),
      min_feed_mm_per_min_(min_feed_mm_per_min),
      target_sigma_mm_(target_sigma_mm),
      feed_mm_per_min_(max_feed_mm_per_min) {
  if (!(max_feed_mm_per_min > 0.0) || !std::isfinite(max_feed_mm_per_min))
    throw std::invalid_argument(
        fmt::format("stroke feed: the feed must be positive, got {:g}", max_feed_mm_per_min));
  if (!(min_feed_mm_per_min > 0.0) || min_feed_mm_per_min > max_feed_mm_per_min)
    throw std::invalid_argument(fmt::format("stroke feed: the minimum feed must lie in (0, {:g}], got {:g}",
                                            max_feed_mm_per_min, min_feed_mm_per_min));
  if (!(target_sigma_mm >= 0.0) || !std::isfinite(target_sigma_mm))
    throw std::invalid_argument(
        fmt::format("stroke feed: the contact target must be zero or positive, got {:g}", target_sigma_mm));
}

void StrokeFeed::add(double feed_mm_per_min, double contact_sigma_mm) {
  if (target_sigma_mm_ == 0.0) return;
  if (!(contact_sigma_mm > 0.0) || !std::isfinite(contact_sigma_mm) || !(feed_mm_per_min > 0.0)) return;
  k_[count_ % kWindow] = contact_sigma_mm / std::sqrt(feed_mm_per_min);
  ++count_;
  const std::size_t n = std::min(count_, kWindow);
  std::array<double, kWindow> sorted = k_;
  std::sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n));
  const double k = n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  const double feed = (target_sigma_mm_ / k) * (target_sigma_mm_ / k);
  feed_mm_per_min_ = std::clamp(feed, min_feed_mm_per_min_, max_feed_mm_per_min_);
}

}  // namespace palp::scan

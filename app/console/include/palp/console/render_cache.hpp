#pragma once
// The images the console renders from a scan's samples (GET map.png, modulus.png, std.png, posterior, and
// the value ranges of GET /api/compare), kept so that a page refreshing the view of a scan that
// has not moved, or the compare view, costs nothing. The server owns one RenderCaches, shared by
// its requests (no image is kept process-wide).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <variant>
#include <vector>

#include "palp/mapping/scan/maps/scan_map.hpp"

namespace palp::console {

// Images of scans by scan id, sample count and a variant (e.g. a colour range). An image of a
// new sample count of a scan drops that scan's older images (they are stale); past `capacity`
// images the oldest goes. Thread-safe.
template <typename Variant, typename Image>
class ScanRenderCache {
 public:
  explicit ScanRenderCache(std::size_t capacity) : capacity_(capacity) {}

  // The image kept for the key, or the one `render()` makes, which is kept: the only way an
  // image gets in. It renders outside the lock (requests for other images do not wait); a
  // render that throws keeps nothing.
  template <typename Render>
  std::shared_ptr<const Image> get_or_render(std::int64_t scan_id, std::size_t samples,
                                             const Variant& variant, Render&& render) {
    if (auto kept = find(scan_id, samples, &variant)) return kept;
    auto image = std::make_shared<const Image>(std::forward<Render>(render)());
    std::lock_guard lock(mutex_);
    std::erase_if(entries_, [&](const Entry& e) {
      return e.scan_id == scan_id && (e.samples != samples || e.variant == variant);
    });
    if (!entries_.empty() && entries_.size() >= capacity_) entries_.erase(entries_.begin());
    entries_.push_back({scan_id, samples, variant, image});
    return image;
  }

  // An image kept of these samples, in whichever variant; null if none.
  std::shared_ptr<const Image> find_any(std::int64_t scan_id, std::size_t samples) const {
    return find(scan_id, samples, nullptr);
  }

  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return entries_.size();
  }

 private:
  struct Entry {
    std::int64_t scan_id;
    std::size_t samples;
    Variant variant;
    std::shared_ptr<const Image> image;
  };

  std::shared_ptr<const Image> find(std::int64_t scan_id, std::size_t samples, const Variant* variant) const {
    std::lock_guard lock(mutex_);
    for (const Entry& e : entries_) {
      if (e.scan_id == scan_id && e.samples == samples && (variant == nullptr || e.variant == *variant))
        return e.image;
    }
    return nullptr;
  }

  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

// A colour range asked for (?min=&max=), in N/mm; none: the map's own.
struct ColourRange {
  std::optional<double> min, max;
  bool operator==(const ColourRange&) const = default;
};

struct RenderCaches {
  // GET map.png, by colour range; and the maps' own value ranges for GET /api/compare.
  ScanRenderCache<ColourRange, scan::MapImage> maps{16};
  // GET modulus.png, by colour range (kPa): kept apart, so that the compare view's value ranges
  // are always a stiffness map's.
  ScanRenderCache<ColourRange, scan::MapImage> modulus_maps{8};
  // GET std.png and posterior: each a replay of an adaptive scan's samples into its Gaussian
  // process.
  ScanRenderCache<std::monostate, scan::PosteriorImage> posteriors{4};
};

}  // namespace palp::console

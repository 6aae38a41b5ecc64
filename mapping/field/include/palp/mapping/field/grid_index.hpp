#pragma once
// A point of a scan's grid by its column (x) and row (y) index; index (0, 0) is the region's
// origin. Ordered, so that sets of probed points are cheap.

namespace palp::field {

struct GridIndex {
  int ix = 0;
  int iy = 0;
  friend bool operator==(const GridIndex&, const GridIndex&) = default;
  // clang-tidy 14 reads the defaulted comparison as a comparison with a literal 0.
  friend auto operator<=>(const GridIndex&, const GridIndex&) = default;  // NOLINT(modernize-use-nullptr)
};

}  // namespace palp::field

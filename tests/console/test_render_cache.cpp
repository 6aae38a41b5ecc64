// The console's render caches (render_cache.hpp): an image is rendered once per scan, sample
// count and variant; a new sample count drops the scan's older images; the oldest goes past the
// capacity; a render that throws keeps nothing.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "palp/console/render_cache.hpp"

namespace palp::console {
namespace {

using Cache = ScanRenderCache<int, std::string>;

// Renders "scan/samples/variant", counting the renders.
struct Renderer {
  int renders = 0;
  std::shared_ptr<const std::string> operator()(Cache& cache, std::int64_t scan, std::size_t samples,
                                                int variant) {
    return cache.get_or_render(scan, samples, variant, [&] {
      ++renders;
      return std::to_string(scan) + "/" + std::to_string(samples) + "/" + std::to_string(variant);
    });
  }
};

TEST(ScanRenderCache, AnImageIsRenderedOncePerKey) {
  Cache cache(16);
  Renderer r;
  EXPECT_EQ(*r(cache, 1, 10, 0), "1/10/0");
  EXPECT_EQ(*r(cache, 1, 10, 0), "1/10/0");
  EXPECT_EQ(r.renders, 1);
  EXPECT_EQ(*r(cache, 1, 10, 1), "1/10/1");  // another variant of the same samples
  EXPECT_EQ(*r(cache, 2, 10, 0), "2/10/0");  // another scan
  EXPECT_EQ(r.renders, 3);
  EXPECT_EQ(cache.size(), 3u);
}

TEST(ScanRenderCache, NewSamplesOfAScanDropItsOlderImagesOnly) {
  Cache cache(16);
  Renderer r;
  r(cache, 1, 10, 0);
  r(cache, 1, 10, 1);
  r(cache, 2, 10, 0);
  EXPECT_TRUE(cache.find_any(1, 10));
  r(cache, 1, 11, 0);
  EXPECT_FALSE(cache.find_any(1, 10));
  EXPECT_EQ(*cache.find_any(1, 11), "1/11/0");
  EXPECT_TRUE(cache.find_any(2, 10));
  EXPECT_EQ(cache.size(), 2u);
}

TEST(ScanRenderCache, FindAnyTakesWhicheverVariantIsKept) {
  Cache cache(16);
  Renderer r;
  EXPECT_FALSE(cache.find_any(1, 10));
  r(cache, 1, 10, 7);
  EXPECT_EQ(*cache.find_any(1, 10), "1/10/7");
  EXPECT_FALSE(cache.find_any(1, 9));
}

TEST(ScanRenderCache, PastTheCapacityTheOldestGoes) {
  Cache cache(2);
  Renderer r;
  r(cache, 1, 1, 0);
  r(cache, 2, 1, 0);
  r(cache, 3, 1, 0);
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_FALSE(cache.find_any(1, 1));
  EXPECT_TRUE(cache.find_any(2, 1));
  EXPECT_TRUE(cache.find_any(3, 1));
}

TEST(ScanRenderCache, ARenderThatThrowsKeepsNothing) {
  Cache cache(4);
  EXPECT_THROW(
      cache.get_or_render(1, 1, 0, []() -> std::string { throw std::invalid_argument("no samples"); }),
      std::invalid_argument);
  EXPECT_EQ(cache.size(), 0u);
  Renderer r;
  EXPECT_EQ(*r(cache, 1, 1, 0), "1/1/0");
  EXPECT_EQ(r.renders, 1);
}

}  // namespace
}  // namespace palp::console

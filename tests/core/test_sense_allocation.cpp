// The sensing hot path must not touch the heap (fixed-size Eigen, closed forms): this
// suite replaces the global operator new with a counting one.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "palp/core/force_sensor.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"

namespace {
thread_local bool g_counting = false;
thread_local int g_allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace palp::core {
namespace {

TEST(SenseAllocation, SenseDoesNotAllocate) {
  const RobotParameters params = table_ii_parameters();
  const IntrinsicForceSensor sensor(params);
  const WrenchPrior contact = WrenchPrior::point_contact_with_friction(Vector3::UnitX(), Vector3::UnitY());
  const WrenchPrior xy = WrenchPrior::xy_plane();
  const WrenchPrior normal = WrenchPrior::frictionless_normal(Vector3::UnitX());
  const Configuration bent{deg_to_rad(45.0), deg_to_rad(135.0)};
  const Configuration straight{kTheta0, 0.2};
  const Vector3 tau = actuation_forces(params, bent, Vector6::Zero()) + Vector3(0.1, -0.2, 0.05);
  double sink = 0.0;
  g_allocations = 0;
  g_counting = true;
  for (const Configuration& psi : {bent, straight}) {
    sink += sensor.sense(psi, tau, contact).W_s_B.sum();
    sink += sensor.sense(psi, tau, xy, tau).W_s_B.sum();
    sink += sensor.sense(psi, tau, normal).W_s_B.sum();
  }
  g_counting = false;
  EXPECT_EQ(g_allocations, 0);
  EXPECT_TRUE(std::isfinite(sink));
  // The counter works: a vector allocates.
  g_counting = true;
  {
    std::vector<int> v(10);
    sink += v.size();
  }
  g_counting = false;
  EXPECT_GT(g_allocations, 0);
}

}  // namespace
}  // namespace palp::core

#include "palp/console/connection_limit.hpp"

#include <sys/resource.h>

#include <algorithm>

namespace palp::console {

std::size_t default_max_connections() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return 256;
  const auto soft = static_cast<std::size_t>(limit.rlim_cur);
  const std::size_t beyond_reserve = soft > kReservedDescriptors ? soft - kReservedDescriptors : 0;
  return std::max<std::size_t>(4, std::min({std::size_t{256}, soft / 2, beyond_reserve}));
}

std::unique_ptr<ConnectionSlots::Slot> ConnectionSlots::try_take() {
  std::size_t n = in_use_.load();
  do {
    if (n >= limit_) return nullptr;
  } while (!in_use_.compare_exchange_weak(n, n + 1));
  return std::make_unique<Slot>(*this);
}

std::chrono::milliseconds AcceptBackoff::next() {
  wait_ = wait_.count() == 0 ? std::chrono::milliseconds(10)
                             : std::min(wait_ * 2, std::chrono::milliseconds(1000));
  return wait_;
}

}  // namespace palp::console

#include "palp/console/auth_throttle.hpp"

#include <algorithm>

namespace palp::console {

AuthThrottle::AuthThrottle(Now now, Policy policy) : now_(std::move(now)), policy_(policy) {}

std::optional<std::chrono::seconds> AuthThrottle::retry_after(const std::string& address) {
  const auto now = now_();
  std::lock_guard lock(mutex_);
  const auto it = records_.find(address);
  if (it == records_.end() || now >= it->second.blocked_until) return std::nullopt;
  const auto left = it->second.blocked_until - now;
  return std::max(std::chrono::seconds(1), std::chrono::ceil<std::chrono::seconds>(left));
}

void AuthThrottle::failed(const std::string& address) {
  const auto now = now_();
  std::lock_guard lock(mutex_);
  if (records_.size() >= policy_.max_addresses && records_.find(address) == records_.end())
    forget_oldest_locked();
  Record& r = records_[address];
  // A quiet window after the last failure (or the last wait) starts the count again.
  if (r.failures > 0 && now - std::max(r.last_failure, r.blocked_until) > policy_.window) r.failures = 0;
  ++r.failures;
  r.last_failure = now;
  const int over = r.failures - policy_.free_failures;
  if (over < 0) return;
  auto wait = policy_.first_backoff;
  for (int i = 0; i < over && wait < policy_.max_backoff; ++i) wait *= 2;
  r.blocked_until = now + std::min(wait, policy_.max_backoff);
}

void AuthThrottle::succeeded(const std::string& address) {
  std::lock_guard lock(mutex_);
  records_.erase(address);
}

void AuthThrottle::forget_oldest_locked() {
  const auto oldest = std::min_element(records_.begin(), records_.end(), [](const auto& a, const auto& b) {
    return a.second.last_failure < b.second.last_failure;
  });
  if (oldest != records_.end()) records_.erase(oldest);
}

}  // namespace palp::console

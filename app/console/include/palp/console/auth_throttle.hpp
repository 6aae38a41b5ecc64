#pragma once
// Failed token attempts, counted per client address: after `free_failures` failures within
// `window`, the address must wait (429, Retry-After) before it may try again, and each further
// failure doubles the wait up to `max_backoff`. A correct token clears the address's count.
// The clock is given, so that tests step it rather than wait on it.

#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace palp::console {

struct AuthThrottlePolicy {
  int free_failures = 5;
  std::chrono::steady_clock::duration window = std::chrono::minutes(1);
  std::chrono::steady_clock::duration first_backoff = std::chrono::seconds(1);
  std::chrono::steady_clock::duration max_backoff = std::chrono::minutes(1);
  std::size_t max_addresses = 4096;  // the oldest are forgotten beyond this
};

class AuthThrottle {
 public:
  using Clock = std::chrono::steady_clock;
  using Now = std::function<Clock::time_point()>;

  using Policy = AuthThrottlePolicy;

  explicit AuthThrottle(Now now = &Clock::now, Policy policy = {});

  // How long `address` must still wait (whole seconds, at least 1); nullopt: it may try.
  std::optional<std::chrono::seconds> retry_after(const std::string& address);
  void failed(const std::string& address);
  void succeeded(const std::string& address);

 private:
  struct Record {
    int failures = 0;
    Clock::time_point last_failure{};
    Clock::time_point blocked_until{};
  };
  void forget_oldest_locked();

  Now now_;
  Policy policy_;
  std::mutex mutex_;
  std::map<std::string, Record> records_;
};

}  // namespace palp::console

#include "palp/devices/operator_io/operator_tip_loader.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <string>

#include <fmt/format.h>

#include "palp/core/notation.hpp"

namespace palp::devices::operator_io {
namespace {

constexpr int kPollSliceMs = 100;  // a stop request is seen within this

}  // namespace

OperatorTipLoader::OperatorTipLoader(std::ostream& prompt, int input_fd, bool confirmed,
                                     const std::atomic<bool>& stop)
    : prompt_(prompt), input_fd_(input_fd), confirmed_(confirmed), stop_(stop) {}

devices::Status OperatorTipLoader::confirm(const std::string& instruction) {
  if (confirmed_) {
    prompt_ << "palpate: " << instruction << " (--yes: not waiting)" << std::endl;
    return devices::ok();
  }
  prompt_ << "palpate: " << instruction << ", then press Enter " << std::flush;
  while (true) {
    if (stop_.load()) {
      prompt_ << std::endl;
      return devices::make_error(devices::DeviceErrorKind::kInterrupted, "weights", "stopped at the prompt");
    }
    pollfd p{input_fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, kPollSliceMs);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      return devices::make_error(devices::DeviceErrorKind::kDisconnected, "weights",
                                 fmt::format("reading the confirmation: errno {}", errno));
    }
    if (n == 0) continue;
    char c = 0;
    const ::ssize_t got = ::read(input_fd_, &c, 1);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      prompt_ << std::endl;
      return devices::make_error(devices::DeviceErrorKind::kDisconnected, "weights",
                                 "the operator's input ended before the confirmation");
    }
    if (c == '\n') return devices::ok();
  }
}

devices::Status OperatorTipLoader::apply(double mass_g, double direction_rad) {
  auto s =
      confirm(fmt::format("hang {:g} g in total on the pulley (the thread at {:g} deg from the base x axis)",
                          mass_g, core::rad_to_deg(direction_rad)));
  if (s) loaded_ = true;
  return s;
}

devices::Status OperatorTipLoader::remove() {
  if (stop_.load()) {
    if (loaded_) prompt_ << "palpate: take every weight off the pulley" << std::endl;
    loaded_ = false;
    return devices::ok();
  }
  auto s = confirm("take every weight off the pulley (nothing may hang on the tip)");
  if (s) loaded_ = false;
  return s;
}

}  // namespace palp::devices::operator_io

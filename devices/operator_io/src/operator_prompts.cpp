#include "palp/devices/operator_io/operator_prompts.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "palp/core/notation.hpp"

namespace palp::devices::operator_io {
namespace {

devices::DeviceError stopped_by_operator() {
  return devices::make_error(devices::DeviceErrorKind::kInterrupted, "operator", "stopped; nothing stored");
}

}  // namespace

bool stdin_is_terminal() { return isatty(STDIN_FILENO) == 1; }

devices::Expected<double> PromptAngleReader::actual_theta_L_rad(const core::Configuration& desired, int index,
                                                                int count) {
  for (;;) {
    out_ << fmt::format(
                "pose {}/{}: theta_L {:.2f} deg, delta {:.1f} deg commanded; measured theta_L in deg "
                "(q to stop): ",
                index + 1, count, core::rad_to_deg(desired.theta_L_rad), core::rad_to_deg(desired.delta_rad))
         << std::flush;
    std::string line;
    if (stop_.load() || !std::getline(in_, line) || stop_.load()) return stopped_by_operator();
    const auto b = line.find_first_not_of(" \t\r");
    const auto e = line.find_last_not_of(" \t\r");
    const std::string t = b == std::string::npos ? "" : line.substr(b, e - b + 1);
    if (t == "q") return stopped_by_operator();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (!t.empty() && end == t.c_str() + t.size() && errno == 0 && std::isfinite(v) && v > -90.0 &&
        v <= 180.0) {
      return core::deg_to_rad(v);
    }
    out_ << fmt::format("'{}' is not an angle in degrees in (-90, 180]; again\n", t);
  }
}

devices::Status OperatorWeights::confirmed(const std::string& request) {
  if (stop_.load()) return stopped_by_operator();
  if (!confirm_) {
    out_ << request << "\n" << std::flush;
    return devices::ok();
  }
  out_ << request << "; press Enter when done (q to stop): " << std::flush;
  std::string line;
  if (!std::getline(in_, line) || stop_.load() || line.find('q') != std::string::npos)
    return stopped_by_operator();
  return devices::ok();
}

devices::Status OperatorWeights::hang(int channel, double mass_g) {
  return confirmed(fmt::format("hang {:g} g on backbone {}", mass_g, channel + 1));
}

devices::Status OperatorWeights::remove(int channel) {
  // Always asked for, even after a stop: the mass must come off.
  const bool ask = confirm_ && !stop_.load();
  out_ << fmt::format("take the mass off backbone {}", channel + 1)
       << (ask ? "; press Enter when done: " : "\n") << std::flush;
  if (!ask) return devices::ok();
  std::string line;
  std::getline(in_, line);
  return devices::ok();
}

devices::Status PromptMarkSighter::place_tip_over(const Eigen::Vector2d& p_K_m, int index, int count) {
  out_ << fmt::format(
              "mark {}/{} at sample ({:g}, {:g}) mm: jog the stage until the tip is over it (x MM or y MM "
              "moves it), then press Enter (q to stop)\n",
              index + 1, count, core::m_to_mm(p_K_m.x()), core::m_to_mm(p_K_m.y()))
       << std::flush;
  for (;;) {
    out_ << "> " << std::flush;
    std::string line;
    if (stop_.load() || !std::getline(in_, line) || stop_.load()) return stopped_by_operator();
    const auto b = line.find_first_not_of(" \t\r");
    const auto e = line.find_last_not_of(" \t\r");
    const std::string t = b == std::string::npos ? "" : line.substr(b, e - b + 1);
    if (t.empty()) return devices::ok();
    if (t == "q") return stopped_by_operator();
    if ((t[0] == 'x' || t[0] == 'y') && t.size() > 1) {
      const std::string number = t.substr(1);
      char* end = nullptr;
      errno = 0;
      const double mm = std::strtod(number.c_str(), &end);
      if (end != number.c_str() && *end == '\0' && errno == 0 && std::isfinite(mm) && std::abs(mm) <= 100.0) {
        core::Vector3 d = core::Vector3::Zero();
        d(t[0] == 'x' ? 0 : 1) = core::mm_to_m(mm);
        const core::Vector3 rates = stage_.max_rate_mm_per_min();
        if (auto s = stage_.move_by(d, std::min(rates(0), rates(1))); !s) return s;
        if (auto p = stage_.position_m()) {
          out_ << fmt::format("stage at ({:.3f}, {:.3f}) mm\n", core::m_to_mm((*p)(0)),
                              core::m_to_mm((*p)(1)));
        } else {
          return p.error();
        }
        continue;
      }
    }
    out_ << fmt::format(
        "'{}': Enter when the tip is over the mark, x MM / y MM to jog (|MM| <= 100), q to stop\n", t);
  }
}

}  // namespace palp::devices::operator_io

#include "palp/devices/operator_io/pulley_loader.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "palp/core/notation.hpp"
#include "palp/devices/uri.hpp"

namespace palp::devices::operator_io {
namespace {

constexpr std::string_view kGreeting = "# palpate-pulley";
constexpr int kMaxSkippedLines = 20;

std::string format_number(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6f", v);
  return buffer;
}

}  // namespace

PulleyLoader::PulleyLoader(std::unique_ptr<LineTransport> transport, PulleyOptions options)
    : transport_(std::move(transport)), options_(std::move(options)) {
  if (!transport_) throw std::logic_error("PulleyLoader: a transport is required");
}

Status PulleyLoader::connect() {
  std::string first;  // the first line that was not the greeting, for the error
  for (int i = 0; i < kMaxSkippedLines; ++i) {
    auto line = transport_->read_line(options_.reply_timeout);
    if (!line) {
      if (first.empty() || line.error().kind != DeviceErrorKind::kTimeout) return line.error();
      break;
    }
    if (line->rfind(kGreeting, 0) == 0) return ok();
    if (first.empty()) first = *line;
  }
  return make_error(DeviceErrorKind::kProtocol, options_.device,
                    "no '# palpate-pulley' greeting from " + transport_->address() + " (it sent '" + first +
                        "'): not a pulley");
}

Status PulleyLoader::command(const std::string& line) {
  if (auto w = transport_->write_line(line); !w) return w;
  for (int i = 0; i < kMaxSkippedLines; ++i) {
    auto reply = transport_->read_line(options_.reply_timeout);
    if (!reply) return reply.error();
    if (*reply == "ok") return ok();
    if (reply->rfind("error:", 0) == 0)
      return make_error(DeviceErrorKind::kDeviceError, options_.device, "'" + line + "': " + *reply);
    if (reply->rfind("#", 0) == 0) continue;  // information
    return make_error(DeviceErrorKind::kProtocol, options_.device,
                      "'" + line + "': unexpected answer '" + *reply + "'");
  }
  return make_error(DeviceErrorKind::kProtocol, options_.device, "'" + line + "': no answer among the lines");
}

Status PulleyLoader::apply(double mass_g, double direction_rad) {
  if (!std::isfinite(mass_g) || mass_g < 0.0 || !std::isfinite(direction_rad))
    throw std::invalid_argument("pulley: load " + std::to_string(mass_g) + " g at " +
                                std::to_string(direction_rad) + " rad is not a load");
  return command("LOAD " + format_number(mass_g) + " " + format_number(core::rad_to_deg(direction_rad)));
}

Status PulleyLoader::remove() { return command("UNLOAD"); }

Status PulleyLoader::hang(int channel, double mass_g) {
  if (channel < 0 || channel > 2 || !std::isfinite(mass_g) || mass_g < 0.0)
    throw std::invalid_argument("pulley: " + std::to_string(mass_g) + " g on backbone index " +
                                std::to_string(channel) + " is not a load");
  return command("HANG " + std::to_string(channel + 1) + " " + format_number(mass_g));
}

Status PulleyLoader::remove(int channel) {
  if (channel < 0 || channel > 2)
    throw std::invalid_argument("pulley: backbone index " + std::to_string(channel) + " outside 0..2");
  return command("UNHANG " + std::to_string(channel + 1));
}

Expected<std::unique_ptr<PulleyLoader>> open_pulley_loader(std::string_view uri, PulleyOptions options,
                                                           const TransportOpener& opener) {
  const DeviceUri parsed = parse_device_uri(uri);
  TransportOptions topts;
  topts.device = options.device;
  auto t = opener.open(parsed, topts);
  if (!t) return t.error();
  auto loader = std::make_unique<PulleyLoader>(std::move(*t), std::move(options));
  if (auto c = loader->connect(); !c) return c.error();
  return loader;
}

}  // namespace palp::devices::operator_io

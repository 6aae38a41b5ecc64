#pragma once
// Driver for a pulley rig that hangs weights on command ("# palpate-pulley 1.0", the line
// protocol of the simulator's pulley, sim/pulley_emulator.hpp): on the tip (`LOAD <g> <deg>`,
// `UNLOAD`) for the force validation, and on one backbone (`HANG <ch> <g>`, `UNHANG <ch>`) for
// the load-cell calibration, each answered `ok` or `error: <why>`.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

#include "palp/devices/operator_io/calibration_weights.hpp"
#include "palp/devices/operator_io/tip_loader.hpp"
#include "palp/devices/transport.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::devices::operator_io {

struct PulleyOptions {
  std::string device = "weights";
  std::chrono::milliseconds reply_timeout{2000};  // wall clock, per command
};

class PulleyLoader final : public TipLoader, public CalibrationWeights {
 public:
  PulleyLoader(std::unique_ptr<LineTransport> transport, PulleyOptions options = {});

  // Waits for the greeting; kProtocol for another device (lines, but no greeting), kTimeout for
  // silence.
  Status connect();
  // kDeviceError for an `error:` answer (the message carries it), kProtocol for garbage.
  Status apply(double mass_g, double direction_rad) override;
  Status remove() override;
  // `channel` 0..2 (backbones 1..3); throws std::invalid_argument outside it or for a bad mass.
  Status hang(int channel, double mass_g) override;
  Status remove(int channel) override;

 private:
  Status command(const std::string& line);

  std::unique_ptr<LineTransport> transport_;
  PulleyOptions options_;
};

// Opens (through `opener`) and connects the pulley at `uri` (device "weights"). Throws
// core::ConfigError on a malformed URI.
Expected<std::unique_ptr<PulleyLoader>> open_pulley_loader(
    std::string_view uri, PulleyOptions options = {},
    const TransportOpener& opener = default_transport_opener());

}  // namespace palp::devices::operator_io

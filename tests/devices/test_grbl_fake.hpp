#pragma once
// Recorded GRBL 1.1 byte streams and a FakeTransport scripted as a minimal GRBL 1.1h,
// shared by the driver tests.

#include <memory>
#include <string>

#include "fake_transport.hpp"
#include "palp/devices/grbl/grbl_protocol.hpp"

namespace palp::devices::testing {

inline const std::string kBanner = "\r\nGrbl 1.1h ['$' for help]\r\n";
inline const std::string kSettingsDump =
    "$0=10\r\n$1=25\r\n$10=1\r\n$20=0\r\n$22=0\r\n$110=1000.000\r\n$111=1000.000\r\n$112=500.000\r\n"
    "$120=50.000\r\n$121=50.000\r\n$122=25.000\r\n$130=200.000\r\n$131=150.000\r\n$132=50.000\r\nok\r\n";
inline const std::string kIdleReport = "<Idle|MPos:0.000,0.000,0.000|FS:0,0|WCO:0.000,0.000,0.000>\r\n";

// A FakeTransport that answers reset, `$$`, `?` (Idle at `report`), G-code lines and
// `G4 P0` with ok. Tests add rules before it (expect_* wins over on_*).
inline std::unique_ptr<FakeTransport> make_grbl_fake(const std::string& device = "stage",
                                                     const std::string& report = kIdleReport) {
  auto fake = std::make_unique<FakeTransport>(device);
  fake->on_byte(grbl::grbl_rt::kSoftReset, {kBanner});
  fake->on_line("$$", {kSettingsDump});
  fake->on_byte(grbl::grbl_rt::kStatusQuery, {report});
  fake->responder([](const std::string& /*written*/, bool realtime) -> std::optional<FakeTransport::Reply> {
    if (realtime) return std::nullopt;
    return FakeTransport::Reply{"ok\r\n"};
  });
  return fake;
}

}  // namespace palp::devices::testing

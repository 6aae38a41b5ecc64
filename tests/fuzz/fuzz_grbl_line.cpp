// libFuzzer target: GRBL 1.1 line classification, status-report and setting parsers,
// and the line framer, on arbitrary bytes. They must never crash, hang or read out of
// bounds, and a parsed report must be self-consistent.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "palp/devices/grbl/grbl_protocol.hpp"
#include "palp/devices/transport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace palp::devices;
  using namespace palp::devices::grbl;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  LineFramer framer(256);
  framer.feed(bytes);
  framer.feed("\n");
  while (framer.has_line()) {
    const std::string line = framer.pop();
    if (line.size() > 256) std::abort();
    const GrblLine l = classify_grbl_line(line);
    (void)to_string(l.kind);
    if (l.kind == GrblLineKind::kError) (void)grbl_error(l.code, "fuzz", line);
    if (l.kind == GrblLineKind::kAlarm) (void)grbl_alarm(l.code, "fuzz", line);
    if (auto s = parse_grbl_setting(line)) {
      GrblSettings settings;
      settings.apply(s->first, s->second);
    }
    auto st = parse_grbl_status(line);
    if (st) {
      if (!st->mpos_mm && !st->wpos_mm) std::abort();
      if (l.kind != GrblLineKind::kStatus) std::abort();
      const auto m = machine_position_mm(*st, AxisValues{1.0, 2.0, 3.0});
      if (!m) std::abort();
      for (double v : *m)
        if (std::isnan(v)) std::abort();
    }
  }
  // The raw bytes as one line too (no framing), as a driver would never see them.
  (void)classify_grbl_line(bytes);
  (void)parse_grbl_status(bytes);
  return 0;
}

// libFuzzer target: the load-cell board line parser on arbitrary bytes. A line that
// parses as a reading must re-format to a line that parses to the same counts.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "palp/devices/load_cell_protocol.hpp"
#include "palp/devices/transport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace palp::devices;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  LineFramer framer(128);
  framer.feed(bytes);
  framer.feed("\r\n");
  while (framer.has_line()) {
    const std::string line = framer.pop();
    const LoadCellLine l = parse_load_cell_line(line);
    if (l.kind == LoadCellLineKind::kReading) {
      const std::string again = format_load_cell_line(l.counts);
      const LoadCellLine r = parse_load_cell_line(std::string_view(again).substr(0, again.size() - 2));
      if (r.kind != LoadCellLineKind::kReading || r.counts != l.counts) std::abort();
    } else if (l.kind == LoadCellLineKind::kInfo) {
      (void)parse_load_cell_rate_hz(l.text);
    }
  }
  (void)parse_load_cell_line(bytes);
  return 0;
}

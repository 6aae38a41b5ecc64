#pragma once
// A pulley that hangs calibrated weights on the robot's tip, as the operator of the paper's
// Experiment I does: a thread tied at the tip point T runs over a pulley set so that the
// force is parallel to the XY-plane of the base frame B. The simulated rig hangs them on
// command, through a line protocol a host speaks like any other device's:
//
//   on connect         "# palpate-pulley 1.0"
//   LOAD <g> <deg>     hang <g> grams (in total, 0..kMaxLoadG) pulling the tip along
//                      (cos deg, sin deg, 0) in B -> "ok"
//   UNLOAD             take the tip's weights off -> "ok"
//   HANG <ch> <g>      hang <g> grams (0..kMaxLoadG) on backbone <ch> (1..3), for the
//                      load-cell calibration -> "ok"
//   UNHANG <ch>        take the mass off backbone <ch> -> "ok"
//   ?                  "load <g> <deg>" (what hangs at the tip now)
//   anything else      "error: <why>"
//
// The World applies the force as a pure tip force (World::set_tip_load), so the load cells
// see it through the true robot's statics with the same noise and drift as during a scan; a
// mass on a backbone is World::hang_mass, what the operator hangs to calibrate the cells.
// Not thread-safe: its DevicePort serialises calls.

#include <chrono>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>

#include "palp/devices/sim/world.hpp"
#include "palp/devices/transport.hpp"

namespace palp::devices::sim {

struct PulleyFaults {
  std::chrono::milliseconds response_delay{0};  // hold every answer back this long (wall clock)
};

class PulleyEmulator {
 public:
  static constexpr double kMaxLoadG = 2000.0;

  explicit PulleyEmulator(World& world);

  void connect();
  void disconnect();
  void receive(std::string_view bytes);
  void advance() {}
  std::optional<Duration> next_event() const { return std::nullopt; }
  std::string take_output();
  bool take_disconnect_request() { return false; }

  const PulleyFaults& faults() const { return faults_; }
  void set_faults(PulleyFaults faults) { faults_ = faults; }

  double load_g() const { return load_g_; }
  double direction_deg() const { return direction_deg_; }

 private:
  std::string answer(const std::string& line);
  std::string answer_backbone(const std::string& command, std::istringstream& in, const std::string& line);

  World& world_;
  PulleyFaults faults_;
  LineFramer framer_;
  std::string out_;
  double load_g_ = 0.0;
  double direction_deg_ = 0.0;
};

}  // namespace palp::devices::sim

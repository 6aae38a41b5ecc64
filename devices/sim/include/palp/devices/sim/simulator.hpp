#pragma once
// The whole simulator: one World (physics, clock), a GRBL 1.1 emulator for the stage and
// one for the actuation unit, the load-cell board emulator, the pulley that hangs weights on
// the tip (pulley_emulator.hpp), optional loopback TCP servers,
// in-process transports, and an opener that resolves `sim` URIs to them.
//
//   auto sim = Simulator::from_file("fixtures/sim_world.toml");     // [simulator] + faults
//   sim->start_tcp();                        // stage/actuators/loadcells on 127.0.0.1:0
//   auto stage = open_grbl_stage(sim->tcp_uri("stage"), {}, sim->clock());
//   // or in-process, no sockets: "sim" URIs opened through sim->opener() reach this simulator
//   auto robot = open_robot("sim", "sim", params, {}, nullptr, sim->opener());
//
// Device names: "stage", "actuators", "loadcells", "weights" (kStage, kActuators, kLoadCells,
// kWeights).
// Destroying the Simulator stops the servers (joins their threads, closes every socket).
// Every transport it handed out must be destroyed before it. Simulators share no state:
// several in one process each serve their own devices.

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "palp/devices/sim/device_port.hpp"
#include "palp/devices/sim/fault_injection.hpp"
#include "palp/devices/sim/sim_server.hpp"
#include "palp/devices/sim/world.hpp"
#include "palp/devices/sim/world_config.hpp"
#include "palp/devices/transport.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::devices::sim {

inline constexpr const char* kStage = "stage";
inline constexpr const char* kActuators = "actuators";
inline constexpr const char* kLoadCells = "loadcells";
inline constexpr const char* kWeights = "weights";

struct SimulatorConfig {
  WorldConfig world;
  FaultConfig faults;
  GrblEmulatorOptions stage_grbl;
  GrblEmulatorOptions actuators_grbl;
};

// Reads [simulator] (world keys: sim/world_config.hpp) and [simulator.faults]
// (sim/fault_injection.hpp). Throws core::ConfigError naming the key.
SimulatorConfig simulator_config_from_toml(const toml::table& simulator_table,
                                           const std::string& prefix = "simulator");
// A file without [simulator] gives the defaults. Throws ConfigError (key = path on parse errors).
SimulatorConfig simulator_config_from_file(const std::string& path);

class Simulator {
 public:
  // `clock`: share an existing clock (null: one from config.world.clock).
  explicit Simulator(SimulatorConfig config, std::shared_ptr<SimClock> clock = nullptr);
  static std::unique_ptr<Simulator> from_file(const std::string& path);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  World& world() { return *world_; }
  const std::shared_ptr<SimClock>& clock() const { return world_->clock(); }
  const SimulatorConfig& config() const { return config_; }

  GrblPort& stage() { return *stage_; }
  GrblPort& actuators() { return *actuators_; }
  LoadCellPort& load_cells() { return *load_cells_; }
  PulleyPort& weights() { return *weights_; }
  // By name; throws std::invalid_argument for an unknown device.
  DevicePort& port(std::string_view device);

  // An in-process connection to a device (greeting already queued). Throws
  // std::invalid_argument for an unknown device.
  std::unique_ptr<LineTransport> open_transport(std::string_view device, TransportOptions options = {});

  // Loopback TCP servers for the four devices (port 0: OS-chosen). Idempotent.
  // Throws std::runtime_error if a port cannot be bound.
  void start_tcp(std::uint16_t stage_port = 0, std::uint16_t actuators_port = 0,
                 std::uint16_t loadcells_port = 0, std::uint16_t weights_port = 0);
  void stop_tcp();
  bool tcp_running() const { return servers_ != nullptr; }
  // "tcp://127.0.0.1:PORT" / the port; throws std::logic_error when TCP is not running.
  std::string tcp_uri(std::string_view device) const;
  std::uint16_t tcp_port(std::string_view device) const;
  std::size_t open_tcp_connections() const;
  // Connections to `device` closed on arrival because another host held it.
  std::size_t refused_tcp_connections(std::string_view device) const;

  // Opens `sim`, `sim:stage`, ... URIs as in-process transports to this simulator (the
  // device named by TransportOptions::device, or the URI's target) and times them on its
  // clock; other URIs go to default_transport_opener(). Lives as long as the simulator.
  const TransportOpener& opener() const { return *opener_; }

  // Faults from test code (replace the device's current faults).
  void set_faults(std::string_view device, const GrblFaults& faults);  // "stage" or "actuators"
  void set_load_cell_faults(const LoadCellFaults& faults);
  void clear_faults();

 private:
  GrblPort& grbl_port(std::string_view device);

  SimulatorConfig config_;
  std::unique_ptr<World> world_;
  std::unique_ptr<GrblPort> stage_;
  std::unique_ptr<GrblPort> actuators_;
  std::unique_ptr<LoadCellPort> load_cells_;
  std::unique_ptr<PulleyPort> weights_;
  std::unique_ptr<SimTcpServers> servers_;
  std::unique_ptr<TransportOpener> opener_;
};

}  // namespace palp::devices::sim

#include "palp/devices/sim/simulator.hpp"

#include <stdexcept>

#include "palp/config/config_file.hpp"
#include "palp/core/config_error.hpp"
#include "palp/devices/sim/in_process_transport.hpp"
#include "palp/devices/sim/world_config_toml.hpp"

namespace palp::devices::sim {
namespace {

class SimTransportOpener final : public TransportOpener {
 public:
  explicit SimTransportOpener(Simulator& sim) : sim_(sim) {}

 private:
  Expected<std::unique_ptr<LineTransport>> do_open(const DeviceUri& uri,
                                                   const TransportOptions& options) const override {
    if (uri.scheme != DeviceUri::Scheme::kSim) return default_transport_opener().open(uri, options);
    const std::string name = uri.sim_target.empty() ? options.device : uri.sim_target;
    if (name != kStage && name != kActuators && name != kLoadCells && name != kWeights) {
      return make_error(DeviceErrorKind::kConnectFailed, options.device,
                        "'" + uri.text + "': the simulator has no device '" + name +
                            "' (stage, actuators, loadcells, weights)");
    }
    return sim_.open_transport(name, options);
  }

  std::shared_ptr<Clock> do_clock(const DeviceUri& uri) const override {
    if (uri.scheme != DeviceUri::Scheme::kSim) return nullptr;
    return sim_.clock();
  }

  Simulator& sim_;
};

}  // namespace

SimulatorConfig simulator_config_from_toml(const toml::table& simulator_table, const std::string& prefix) {
  SimulatorConfig c;
  c.world = world_config_from_toml(simulator_table, prefix, true);
  if (const auto* node = simulator_table.get("faults")) {
    // world_config_from_toml checked that it is a table.
    c.faults = fault_config_from_toml(*node->as_table(), prefix + ".faults");
  }
  return c;
}

SimulatorConfig simulator_config_from_file(const std::string& path) {
  const config::Document document = config::parse_toml(config::read_config_file(path, "world file"), path);
  if (const toml::table* t = simulator_table_of(document)) return simulator_config_from_toml(*t, "simulator");
  SimulatorConfig c;
  c.world.validate();
  return c;
}

Simulator::Simulator(SimulatorConfig config, std::shared_ptr<SimClock> clock) : config_(std::move(config)) {
  world_ = std::make_unique<World>(config_.world, std::move(clock));
  stage_ = std::make_unique<GrblPort>(kStage, *world_, Unit::kStage, config_.stage_grbl);
  actuators_ = std::make_unique<GrblPort>(kActuators, *world_, Unit::kActuators, config_.actuators_grbl);
  load_cells_ = std::make_unique<LoadCellPort>(kLoadCells, *world_);
  weights_ = std::make_unique<PulleyPort>(kWeights, *world_);
  opener_ = std::make_unique<SimTransportOpener>(*this);
  set_faults(kStage, config_.faults.stage);
  set_faults(kActuators, config_.faults.actuators);
  set_load_cell_faults(config_.faults.loadcells);
}

std::unique_ptr<Simulator> Simulator::from_file(const std::string& path) {
  return std::make_unique<Simulator>(simulator_config_from_file(path));
}

Simulator::~Simulator() { stop_tcp(); }

DevicePort& Simulator::port(std::string_view device) {
  if (device == kStage) return *stage_;
  if (device == kActuators) return *actuators_;
  if (device == kLoadCells) return *load_cells_;
  if (device == kWeights) return *weights_;
  throw std::invalid_argument("simulator: unknown device '" + std::string(device) +
                              "' (expected stage, actuators, loadcells or weights)");
}

GrblPort& Simulator::grbl_port(std::string_view device) {
  if (device == kStage) return *stage_;
  if (device == kActuators) return *actuators_;
  throw std::invalid_argument("simulator: '" + std::string(device) +
                              "' is not a GRBL device (stage or actuators)");
}

std::unique_ptr<LineTransport> Simulator::open_transport(std::string_view device, TransportOptions options) {
  DevicePort& p = port(device);
  return std::make_unique<InProcessTransport>(p, clock(), std::move(options));
}

void Simulator::start_tcp(std::uint16_t stage_port, std::uint16_t actuators_port,
                          std::uint16_t loadcells_port, std::uint16_t weights_port) {
  if (servers_) return;
  servers_ = std::make_unique<SimTcpServers>(
      std::vector<SimTcpServers::Endpoint>{{stage_.get(), stage_port},
                                           {actuators_.get(), actuators_port},
                                           {load_cells_.get(), loadcells_port},
                                           {weights_.get(), weights_port}},
      clock());
}

void Simulator::stop_tcp() {
  if (!servers_) return;
  servers_->stop();
  servers_.reset();
}

std::string Simulator::tcp_uri(std::string_view device) const {
  if (!servers_) throw std::logic_error("simulator: TCP servers are not running");
  return servers_->uri(std::string(device));
}

std::uint16_t Simulator::tcp_port(std::string_view device) const {
  if (!servers_) throw std::logic_error("simulator: TCP servers are not running");
  return servers_->port(std::string(device));
}

std::size_t Simulator::open_tcp_connections() const { return servers_ ? servers_->open_connections() : 0; }

std::size_t Simulator::refused_tcp_connections(std::string_view device) const {
  if (!servers_) throw std::logic_error("refused_tcp_connections: the TCP servers are not running");
  return servers_->refused_connections(std::string(device));
}

void Simulator::set_faults(std::string_view device, const GrblFaults& faults) {
  grbl_port(device).with_emulator([&](GrblEmulator& e) { e.set_faults(faults); });
}

void Simulator::set_load_cell_faults(const LoadCellFaults& faults) {
  load_cells_->with_emulator([&](LoadCellEmulator& e) { e.set_faults(faults); });
}

void Simulator::clear_faults() {
  set_faults(kStage, GrblFaults{});
  set_faults(kActuators, GrblFaults{});
  set_load_cell_faults(LoadCellFaults{});
}

}  // namespace palp::devices::sim

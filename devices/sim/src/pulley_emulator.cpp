#include "palp/devices/sim/pulley_emulator.hpp"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "palp/core/notation.hpp"

namespace palp::devices::sim {

PulleyEmulator::PulleyEmulator(World& world) : world_(world) {}

void PulleyEmulator::connect() {
  framer_.clear();
  out_ = "# palpate-pulley 1.0\r\n";
}

void PulleyEmulator::disconnect() {
  // The weights stay where they hang when the host goes away, as on the rig.
  framer_.clear();
  out_.clear();
}

void PulleyEmulator::receive(std::string_view bytes) {
  framer_.feed(bytes);
  while (framer_.has_line()) out_ += answer(framer_.pop()) + "\r\n";
}

std::string PulleyEmulator::answer(const std::string& line) {
  std::istringstream in(line);
  std::string command;
  in >> command;
  if (command == "?") return fmt::format("load {:.6g} {:.6g}", load_g_, direction_deg_);
  if (command == "UNLOAD") {
    world_.set_tip_load(Eigen::Vector3d::Zero());
    load_g_ = 0.0;
    return "ok";
  }
  if (command == "HANG" || command == "UNHANG") return answer_backbone(command, in, line);
  if (command != "LOAD")
    return "error: unknown command '" + line + "' (LOAD <g> <deg>, UNLOAD, HANG <ch> <g>, UNHANG <ch>, ?)";
  double grams = 0.0;
  double direction_deg = 0.0;
  std::string rest;
  if (!(in >> grams >> direction_deg) || (in >> rest))
    return "error: expected 'LOAD <g> <deg>', got '" + line + "'";
  if (!std::isfinite(grams) || grams < 0.0 || grams > kMaxLoadG)
    return fmt::format("error: load {} g outside [0, {:g}]", grams, kMaxLoadG);
  if (!std::isfinite(direction_deg)) return "error: the direction must be finite";
  const double phi = core::deg_to_rad(direction_deg);
  const double force_n = core::grams_to_newtons(grams);
  world_.set_tip_load(Eigen::Vector3d(force_n * std::cos(phi), force_n * std::sin(phi), 0.0));
  load_g_ = grams;
  direction_deg_ = direction_deg;
  return "ok";
}

std::string PulleyEmulator::answer_backbone(const std::string& command, std::istringstream& in,
                                            const std::string& line) {
  const bool hang = command == "HANG";
  int channel = 0;
  double grams = 0.0;
  std::string rest;
  if (!(in >> channel) || (hang && !(in >> grams)) || (in >> rest))
    return "error: expected '" + std::string(hang ? "HANG <ch> <g>" : "UNHANG <ch>") + "', got '" + line +
           "'";
  if (channel < 1 || channel > 3) return fmt::format("error: backbone {} outside 1..3", channel);
  if (!std::isfinite(grams) || grams < 0.0 || grams > kMaxLoadG)
    return fmt::format("error: mass {} g outside [0, {:g}]", grams, kMaxLoadG);
  world_.hang_mass(channel - 1, grams);
  return "ok";
}

std::string PulleyEmulator::take_output() {
  std::string s;
  s.swap(out_);
  return s;
}

}  // namespace palp::devices::sim

// Prints docs/configuration-reference.md from the key lists the readers use (every table of a
// scan configuration, the simulator's world included, and the validation plan), or with
// --check FILE compares it with FILE and fails, saying how to regenerate, when they differ.

#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "palp/config/key_list.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/validation_plan.hpp"

namespace {

std::string reference() {
  using palp::config::KeyTable;
  const std::vector<const KeyTable*> scan = palp::scan::scan_config_key_tables();
  const std::vector<const KeyTable*> plan = palp::procedures::validation_plan_key_tables();
  std::string out = palp::config::reference_markdown(
      "Configuration reference",
      "Generated from the key lists the readers use (`tests/config_reference`); do not edit: change the "
      "key list and run\n`build/release/tests/palp_config_reference > docs/configuration-reference.md`. "
      "The prose, the bounds and the\nexamples are in [configuration.md](configuration.md).\n\n"
      "Every error names the full dotted key and reads `dotted.key: message, got value` "
      "(`probe.depth_mm: must be in (0, 5], got 7`);\na TOML syntax error is keyed by `source:line:column`. "
      "\"world's / X\": the simulated world's value when there is one, else X.\n\n"
      "# Scan configuration file",
      scan);
  out += "\n";
  out += palp::config::reference_markdown(
      "Validation plan file", "The plan of `palpate validate --plan` (the paper's Experiment I).", plan);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string text = reference();
  if (argc == 3 && std::string_view(argv[1]) == "--check") {
    std::ifstream in(argv[2], std::ios::binary);
    std::ostringstream file;
    file << in.rdbuf();
    if (in && file.str() == text) return 0;
    std::cerr << argv[2]
              << " is not the reference the key lists give. Regenerate it:\n"
                 "  cmake --build build/release --target palp_config_reference && "
                 "build/release/tests/palp_config_reference > docs/configuration-reference.md\n";
    return 1;
  }
  if (argc != 1) {
    std::cerr << "usage: palp_config_reference [--check FILE]\n";
    return 2;
  }
  std::cout << text;
  return 0;
}

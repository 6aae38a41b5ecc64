#pragma once
// The one way tests find and read files: fixtures/ by name, and whole files by path.

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

namespace palp::testing {

// The path of `name` under fixtures/ (e.g. "test_one_ball.toml", "bad_configs/x.toml").
inline std::string fixture_path(const std::string& name) {
  return (std::filesystem::path(PALP_FIXTURES_DIR) / name).string();
}

// The whole file at `path`, byte for byte ("" when it cannot be read).
inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Replaces the file at `path` with `bytes`.
inline void write_file(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// The text of fixtures/`name`; throws if there is no such file, so that a test of a missing
// fixture fails loudly rather than testing an empty text.
inline std::string read_fixture(const std::string& name) {
  const std::string path = fixture_path(name);
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error("cannot read fixture " + path);
  return read_file(path);
}

// `text` with its [probe] table set to the threshold method (contact at the crossing, the force
// read at depth_mm past it), for the suites whose subject is the contact search or a policy
// timed by it. Throws when the text has no [probe] table.
inline std::string with_threshold_method(std::string text) {
  const std::string curve = "method = \"curve\"";
  if (const auto at = text.find(curve); at != std::string::npos)
    return text.replace(at, curve.size(), "method = \"threshold\"");
  const auto probe = text.find("[probe]\n");
  if (probe == std::string::npos) throw std::runtime_error("with_threshold_method: no [probe] table");
  return text.insert(probe + 8, "method = \"threshold\"\n");
}

}  // namespace palp::testing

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

}  // namespace palp::testing

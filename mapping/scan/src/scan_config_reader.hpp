#pragma once
// Strict reading of one TOML table of the scan configuration: every key asked for is
// remembered, type- and range-checked, and finish() rejects the keys nobody asked for.
// Errors are core::ConfigError with the full dotted key.

#include <array>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace palp::mapping::detail {

// A closed or open interval check for numbers.
struct Range {
  double lo;
  double hi;
  bool lo_open = false;
  bool hi_open = false;
  static Range positive(double hi = 1e300) { return {0.0, hi, true, false}; }
  static Range non_negative(double hi = 1e300) { return {0.0, hi, false, false}; }
  static Range any() { return {-1e300, 1e300, false, false}; }
  bool contains(double v) const;
  std::string describe() const;  // "(0, 5]"
};

class ConfigTable {
 public:
  // `table` may be null (an absent table: every key takes its default).
  ConfigTable(const toml::table* table, std::string prefix);

  const std::string& prefix() const { return prefix_; }
  std::string key(const std::string& name) const;
  bool present() const { return table_ != nullptr; }
  bool has(const std::string& name) const;

  std::optional<double> number(const std::string& name, Range range);
  double number(const std::string& name, double fallback, Range range);
  double required_number(const std::string& name, Range range);
  std::optional<int> integer(const std::string& name, int lo, int hi);
  int integer(const std::string& name, int fallback, int lo, int hi);
  std::optional<std::string> string(const std::string& name);
  std::string string(const std::string& name, const std::string& fallback);
  // One of `choices`; the error lists them.
  std::string choice(const std::string& name, const std::string& fallback,
                     const std::vector<std::string>& choices);
  template <std::size_t N>
  std::optional<std::array<double, N>> numbers(const std::string& name, Range range);
  template <std::size_t N>
  std::array<double, N> required_numbers(const std::string& name, Range range);
  // A sub-table; nullptr when absent; a non-table throws.
  const toml::table* table(const std::string& name);
  // The raw node (type checked by the caller); marks the key as known.
  const toml::node* node(const std::string& name);
  // Marks a key as known without reading it.
  void accept(const std::string& name);

  // Throws for the first key that was never asked for.
  void finish() const;

 private:
  double to_number(const toml::node& n, const std::string& full_key) const;
  const toml::table* table_;
  std::string prefix_;
  std::set<std::string> known_;
};

const char* type_name(const toml::node& n);

}  // namespace palp::mapping::detail

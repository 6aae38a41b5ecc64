#pragma once
// Strict reading of one TOML table: every key asked for is remembered and type-checked
// (numbers optionally range-checked), and finish() rejects the keys nobody asked for.
// Errors are core::ConfigError naming the full dotted key ("probe.depth_mm",
// "simulator.stage.min_mm[2]").

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace palp::config {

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
  // Why `v` is refused, true to the bounds: "must be in (0, 5], got 7" when both are real
  // bounds, else the side it broke: "must be above 0, got -1", "must be at most 1e+300, got 1e+308".
  std::string refusal(double v) const;
};

// How a value of the wrong type is reported. kWithFound adds what was there ("must be a
// number, got a string"; "must be an array of 3 numbers, got 2 elements"); kExpectedOnly
// names only what was wanted ("must be a number"). Each configuration file keeps one wording.
enum class TypeErrors { kWithFound, kExpectedOnly };

class StrictTable {
 public:
  // `table` may be null (an absent table: every key takes its default). `prefix` is the
  // table's dotted name ("" for the root).
  StrictTable(const toml::table* table, std::string prefix, TypeErrors type_errors = TypeErrors::kWithFound);

  const std::string& prefix() const { return prefix_; }
  std::string key(const std::string& name) const;
  bool present() const { return table_ != nullptr; }
  bool has(const std::string& name) const;

  // A finite number (integers are taken as numbers); without a range any finite value.
  std::optional<double> number(const std::string& name);
  std::optional<double> number(const std::string& name, Range range);
  double number(const std::string& name, double fallback, Range range);
  double required_number(const std::string& name, Range range);
  // An integer of any 64-bit value; range checks are the caller's.
  std::optional<std::int64_t> int64(const std::string& name);
  std::optional<int> integer(const std::string& name, int lo, int hi);
  int integer(const std::string& name, int fallback, int lo, int hi);
  std::optional<bool> boolean(const std::string& name);
  std::optional<std::string> string(const std::string& name);
  std::string string(const std::string& name, const std::string& fallback);
  // One of `choices`; the error lists them.
  std::string choice(const std::string& name, const std::string& fallback,
                     const std::vector<std::string>& choices);
  // An array of exactly N finite numbers; errors name the element ("key[1]").
  template <std::size_t N>
  std::optional<std::array<double, N>> numbers(const std::string& name);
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
  std::optional<double> checked_number(const std::string& name, const std::optional<Range>& range);
  template <std::size_t N>
  std::optional<std::array<double, N>> checked_numbers(const std::string& name,
                                                       const std::optional<Range>& range);
  // "must be <expected>", followed by ", got <found>" when the wording names what was found.
  std::string wrong_type(const std::string& expected, const std::string& found) const;

  const toml::table* table_;
  std::string prefix_;
  TypeErrors type_errors_;
  std::set<std::string> known_;
};

// "a table", "an array", "a string", "an integer", "a number", "a boolean", ...
const char* type_name(const toml::node& n);

}  // namespace palp::config

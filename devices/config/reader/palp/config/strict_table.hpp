#pragma once
// Strict reading of one TOML table against its key list (key_list.hpp): a key the list does
// not hold is an "unknown key", every value is type-checked (numbers against the key's range)
// and the defaults are the list's. Errors are core::ConfigError naming the full dotted key,
// in one format: "probe.depth_mm: must be in (0, 5], got 7", "simulator.stage.min_mm[2]:
// must be a number, got a string".
//
// This header and toml_document.hpp are the only ones that show toml++: they are on the
// include path of palp::config_reader, which the rooms that read configuration link
// privately; no public header of config, rig or scan includes them.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "palp/config/key_list.hpp"

namespace palp::config {

class StrictTable {
 public:
  // `table` may be null (an absent table: every key takes its default). `keys` lists the
  // keys the table may hold; `prefix` is the table's dotted name in this file (by default
  // the list's name; "configurations[1]" for an element of an array of tables).
  StrictTable(const toml::table* table, const KeyTable& keys);
  StrictTable(const toml::table* table, const KeyTable& keys, std::string prefix);

  const std::string& prefix() const { return prefix_; }
  const KeyTable& keys() const { return *keys_; }
  std::string key(const Key& k) const;
  std::string key(std::string_view name) const;
  bool present() const { return table_ != nullptr; }
  bool has(const Key& k) const;

  // A finite number (integers are taken as numbers) in the key's range.
  std::optional<double> number(const Key& k);
  double value(const Key& k);  // the number, or the key's default (a key without one: required)
  double required_number(const Key& k);
  // An integer in the key's range (its bounds taken as integers).
  std::optional<std::int64_t> int64(const Key& k);
  std::optional<int> integer(const Key& k);
  int integer_value(const Key& k);  // or the key's default
  std::optional<bool> boolean(const Key& k);
  std::optional<std::string> string(const Key& k);
  std::string string_value(const Key& k);  // or the key's default (default_text without its quotes)
  // One of the key's choices (the default when absent); the error lists them.
  std::string choice(const Key& k);
  // An array of exactly N finite numbers, each in the key's range; errors name the element ("key[1]").
  template <std::size_t N>
  std::optional<std::array<double, N>> numbers(const Key& k);
  template <std::size_t N>
  std::array<double, N> required_numbers(const Key& k);
  // A sub-table; nullptr when absent; a non-table throws.
  const toml::table* table(const Key& k);
  // The raw node (type checked by the caller).
  const toml::node* node(const Key& k);

  // Throws for the first key of the table the list does not hold.
  void finish() const;

  // "must be <expected>, got <found>"
  static std::string wrong_type(const std::string& expected, const std::string& found);

 private:
  const Key& listed(const Key& k) const;
  double to_number(const toml::node& n, const std::string& full_key) const;
  void check_range(const Key& k, double v, const std::string& full_key) const;

  const toml::table* table_;
  const KeyTable* keys_;
  std::string prefix_;
};

// "a table", "an array", "a string", "an integer", "a number", "a boolean", ...
const char* type_name(const toml::node& n);

// The value as the error shows it after "got": 7, "text", an array, ...
std::string shown_value(const toml::node& n);

}  // namespace palp::config

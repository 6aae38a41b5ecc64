#pragma once
// Configuration as data: every TOML table a configuration file may hold is described once, by
// a KeyTable (its dotted name, a one-line doc and one list of its keys: name, type, unit,
// range, default, doc). The list drives the strict reader (a key not in it is "unknown key";
// numbers are checked against its range; defaults are taken from it), the struct's defaults
// (initialised from the key's default) and the configuration reference
// (docs/configuration-reference.md, printed by tests/config_reference). No toml++ here.

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>

namespace palp::config {

// A closed or open interval check for numbers. +-1e300 stands for "no bound".
struct Range {
  double lo = -1e300;
  double hi = 1e300;
  bool lo_open = false;
  bool hi_open = false;
  static constexpr Range positive(double hi = 1e300) { return {0.0, hi, true, false}; }
  static constexpr Range non_negative(double hi = 1e300) { return {0.0, hi, false, false}; }
  static constexpr Range any() { return {-1e300, 1e300, false, false}; }
  static constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static constexpr Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
  bool contains(double v) const;
  bool bounded() const;          // at least one real bound
  std::string describe() const;  // "(0, 5]"
  // Why `v` is refused, true to the bounds: "must be in (0, 5], got 7" when both are real
  // bounds, else the side it broke: "must be above 0, got -1", "must be at most 1e+300, got 1e+308".
  std::string refusal(double v) const;
};

enum class Type {
  kNumber,   // a finite number (an integer is taken as one)
  kInteger,  // a 64-bit integer (range: lo..hi)
  kBoolean,  // true or false
  kString,   // text
  kChoice,   // one of `choices` (a string)
  kNumbers,  // an array of exactly `size` numbers, each in the range
  kList,     // an array of numbers of any length (the range applies to each)
  kTable,    // a sub-table (described by its own KeyTable)
  kTables,   // an array of tables ([[name]], described by its own KeyTable)
  kVariant,  // a value of more than one type (`range_note` says which)
};

// "number", "integer", "array of 3 numbers", ... (for the reference)
std::string describe(Type type, int size);

inline constexpr double kNoDefault = std::numeric_limits<double>::quiet_NaN();

struct Key {
  std::string_view name;
  Type type = Type::kNumber;
  std::string_view unit = "-";
  Range range = Range::any();
  double fallback = kNoDefault;   // the numeric default (kNoDefault: none, or not a number)
  std::string_view default_text;  // the default as the reference shows it ("0.5", "\"sim\"", "(required)")
  std::string_view doc;           // one line
  std::string_view range_note =
      {};        // checks beyond the range ("< outer_diameter_primary_mm"), or the choices
  int size = 0;  // kNumbers: the array's length
  // false: the range is documented here but checked after reading, with the other fields at
  // hand (the simulator's WorldConfig::validate).
  bool range_checked_on_read = true;
  std::span<const std::string_view> choices = {};  // kChoice
};

struct KeyTable {
  std::string_view name;  // dotted ("probe", "simulator.stage", "" for a file's root)
  std::string_view doc;   // one line
  std::span<const Key> keys;
  const Key* find(std::string_view key) const;
  const Key& at(
      std::string_view key) const;  // throws std::logic_error: a reader asked for a key not in its list
};

// The dotted key of `key` in `table` ("probe.depth_mm").
std::string dotted(std::string_view table, std::string_view key);

// The Markdown reference of `tables`, one section per table (`title` is the file's heading).
std::string reference_markdown(std::string_view title, std::string_view intro,
                               std::span<const KeyTable* const> tables);

}  // namespace palp::config

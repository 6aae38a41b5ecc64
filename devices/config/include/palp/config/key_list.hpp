#pragma once
// Configuration as data: every TOML table a configuration file may hold is described once, by
// a KeyTable (its dotted name, a one-line doc and one list of its keys: name, type, unit,
// range, default, doc). The list drives the strict reader (a key not in it is "unknown key";
// numbers are checked against its range; defaults are taken from it), the struct's defaults
// (initialised from the key's default) and the configuration reference
// (docs/configuration-reference.md, printed by tests/config_reference). No toml++ here.

#include <array>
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

// A key's default is written once, in its Key: `fallback` for a number, an integer, a boolean
// (0 or 1) or an array of equal numbers (each element's); `default_text` only for what a
// number cannot say. The structs initialise their members from the Key (fallback_int(),
// fallback_bool(), text_fallback()) and the reference prints the fallback (default_shown()).
struct Key {
  std::string_view name;
  Type type = Type::kNumber;
  std::string_view unit = "-";
  Range range = Range::any();
  double fallback = kNoDefault;  // the numeric default (kNoDefault: none, or not a number)
  // The default as the reference shows it when the fallback cannot say it alone: a string or
  // a choice with its quotes ("\"sim\""), "(required)", or a text around the fallback, which
  // "{}" stands for ("world's / {}", "min({}, region.step_mm)"). Empty: the fallback as it is.
  std::string_view default_text = {};
  std::string_view doc = {};  // one line
  std::string_view range_note =
      {};        // checks beyond the range ("< outer_diameter_primary_mm"), or the choices
  int size = 0;  // kNumbers: the array's length
  // false: the range is documented here but checked after reading, with the other fields at
  // hand (the simulator's WorldConfig::validate).
  bool range_checked_on_read = true;
  std::span<const std::string_view> choices = {};  // kChoice

  constexpr bool has_fallback() const { return fallback == fallback; }  // not NaN
  constexpr int fallback_int() const { return static_cast<int>(fallback); }
  constexpr bool fallback_bool() const { return fallback != 0.0; }
  // A string's or a choice's default: default_text without its quotes.
  constexpr std::string_view text_fallback() const {
    if (default_text.size() >= 2 && default_text.front() == '"' && default_text.back() == '"')
      return default_text.substr(1, default_text.size() - 2);
    return default_text;
  }
};

// A kNumbers key's default: every element its fallback.
template <std::size_t N>
constexpr std::array<double, N> fallback_array(const Key& key) {
  std::array<double, N> out{};
  out.fill(key.fallback);
  return out;
}

// The default as the reference shows it: default_text with "{}" standing for the fallback
// ("0.5", "[500, 500, 500]", "false", "world's / 80"), "-" when there is none.
std::string default_shown(const Key& key);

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

#include "palp/config/strict_table.hpp"

#include <cmath>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"

namespace palp::config {

using core::ConfigError;

bool Range::contains(double v) const {
  const bool above = lo_open ? v > lo : v >= lo;
  const bool below = hi_open ? v < hi : v <= hi;
  return above && below;
}

namespace {

// Range::any() and the one-sided ranges stand for "no bound" with +-1e300: a bound that
// large is not one a user chose, so a message names it only when a value went past it.
bool unbounded(double b) { return std::abs(b) >= 1e299; }

}  // namespace

std::string Range::describe() const {
  const auto bound = [](double b) {
    return unbounded(b) ? std::string(b < 0 ? "-inf" : "inf") : fmt::format("{:g}", b);
  };
  return fmt::format("{}{}, {}{}", lo_open ? "(" : "[", bound(lo), bound(hi), hi_open ? ")" : "]");
}

std::string Range::refusal(double v) const {
  if (!unbounded(lo) && !unbounded(hi)) return fmt::format("must be in {}, got {:g}", describe(), v);
  const bool too_low = lo_open ? !(v > lo) : !(v >= lo);
  if (too_low) {
    return fmt::format("must be {} {:g}, got {:g}", lo_open ? "above" : "at least", lo, v);
  }
  return fmt::format("must be {} {:g}, got {:g}", hi_open ? "below" : "at most", hi, v);
}

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

StrictTable::StrictTable(const toml::table* table, std::string prefix, TypeErrors type_errors)
    : table_(table), prefix_(std::move(prefix)), type_errors_(type_errors) {}

std::string StrictTable::key(const std::string& name) const {
  return prefix_.empty() ? name : prefix_ + "." + name;
}

bool StrictTable::has(const std::string& name) const { return table_ && table_->contains(name); }

const toml::node* StrictTable::node(const std::string& name) {
  known_.insert(name);
  return table_ ? table_->get(name) : nullptr;
}

void StrictTable::accept(const std::string& name) { known_.insert(name); }

std::string StrictTable::wrong_type(const std::string& expected, const std::string& found) const {
  return type_errors_ == TypeErrors::kWithFound ? fmt::format("must be {}, got {}", expected, found)
                                                : fmt::format("must be {}", expected);
}

double StrictTable::to_number(const toml::node& n, const std::string& full_key) const {
  double v = 0.0;
  if (const auto d = n.value_exact<double>()) {
    v = *d;
  } else if (const auto i = n.value_exact<std::int64_t>()) {
    v = static_cast<double>(*i);
  } else {
    throw ConfigError(full_key, wrong_type("a number", type_name(n)));
  }
  if (!std::isfinite(v)) throw ConfigError(full_key, "must be a finite number");
  return v;
}

std::optional<double> StrictTable::checked_number(const std::string& name,
                                                  const std::optional<Range>& range) {
  const toml::node* n = node(name);
  if (!n) return std::nullopt;
  const double v = to_number(*n, key(name));
  if (range && !range->contains(v)) {
    throw ConfigError(key(name), range->refusal(v));
  }
  return v;
}

std::optional<double> StrictTable::number(const std::string& name) {
  return checked_number(name, std::nullopt);
}

std::optional<double> StrictTable::number(const std::string& name, Range range) {
  return checked_number(name, range);
}

double StrictTable::number(const std::string& name, double fallback, Range range) {
  return number(name, range).value_or(fallback);
}

double StrictTable::required_number(const std::string& name, Range range) {
  const auto v = number(name, range);
  if (!v) throw ConfigError(key(name), "required key is missing");
  return *v;
}

std::optional<std::int64_t> StrictTable::int64(const std::string& name) {
  const toml::node* n = node(name);
  if (!n) return std::nullopt;
  const auto v = n->value_exact<std::int64_t>();
  if (!v) throw ConfigError(key(name), wrong_type("an integer", type_name(*n)));
  return *v;
}

std::optional<int> StrictTable::integer(const std::string& name, int lo, int hi) {
  const auto v = int64(name);
  if (!v) return std::nullopt;
  if (*v < lo || *v > hi)
    throw ConfigError(key(name), fmt::format("must be in [{}, {}], got {}", lo, hi, *v));
  return static_cast<int>(*v);
}

int StrictTable::integer(const std::string& name, int fallback, int lo, int hi) {
  return integer(name, lo, hi).value_or(fallback);
}

std::optional<bool> StrictTable::boolean(const std::string& name) {
  const toml::node* n = node(name);
  if (!n) return std::nullopt;
  const auto v = n->value_exact<bool>();
  if (!v) throw ConfigError(key(name), wrong_type("true or false", type_name(*n)));
  return *v;
}

std::optional<std::string> StrictTable::string(const std::string& name) {
  const toml::node* n = node(name);
  if (!n) return std::nullopt;
  const auto v = n->value_exact<std::string>();
  if (!v) throw ConfigError(key(name), wrong_type("a string", type_name(*n)));
  return *v;
}

std::string StrictTable::string(const std::string& name, const std::string& fallback) {
  return string(name).value_or(fallback);
}

std::string StrictTable::choice(const std::string& name, const std::string& fallback,
                                const std::vector<std::string>& choices) {
  const std::string v = string(name, fallback);
  for (const auto& c : choices) {
    if (c == v) return v;
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
  throw ConfigError(key(name), fmt::format("must be one of {}, got \"{}\"", list, v));
}

template <std::size_t N>
std::optional<std::array<double, N>> StrictTable::checked_numbers(const std::string& name,
                                                                  const std::optional<Range>& range) {
  const toml::node* n = node(name);
  if (!n) return std::nullopt;
  const std::string expected = fmt::format("an array of {} numbers", N);
  const auto* arr = n->as_array();
  if (!arr) throw ConfigError(key(name), wrong_type(expected, type_name(*n)));
  if (arr->size() != N)
    throw ConfigError(key(name), wrong_type(expected, fmt::format("{} element{}", arr->size(),
                                                                  arr->size() == 1 ? "" : "s")));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    const std::string element = fmt::format("{}[{}]", key(name), i);
    out[i] = to_number(*arr->get(i), element);
    if (range && !range->contains(out[i])) {
      throw ConfigError(element, range->refusal(out[i]));
    }
  }
  return out;
}

template <std::size_t N>
std::optional<std::array<double, N>> StrictTable::numbers(const std::string& name) {
  return checked_numbers<N>(name, std::nullopt);
}

template <std::size_t N>
std::optional<std::array<double, N>> StrictTable::numbers(const std::string& name, Range range) {
  return checked_numbers<N>(name, range);
}

template <std::size_t N>
std::array<double, N> StrictTable::required_numbers(const std::string& name, Range range) {
  const auto v = numbers<N>(name, range);
  if (!v) throw ConfigError(key(name), "required key is missing");
  return *v;
}

template std::optional<std::array<double, 2>> StrictTable::numbers<2>(const std::string&);
template std::optional<std::array<double, 3>> StrictTable::numbers<3>(const std::string&);
template std::optional<std::array<double, 2>> StrictTable::numbers<2>(const std::string&, Range);
template std::optional<std::array<double, 3>> StrictTable::numbers<3>(const std::string&, Range);
template std::array<double, 2> StrictTable::required_numbers<2>(const std::string&, Range);
template std::array<double, 3> StrictTable::required_numbers<3>(const std::string&, Range);

const toml::table* StrictTable::table(const std::string& name) {
  const toml::node* n = node(name);
  if (!n) return nullptr;
  const auto* t = n->as_table();
  if (!t) throw ConfigError(key(name), wrong_type("a table", type_name(*n)));
  return t;
}

void StrictTable::finish() const {
  if (!table_) return;
  for (auto&& [k, v] : *table_) {
    const std::string name(k.str());
    if (!known_.count(name)) throw ConfigError(key(name), "unknown key");
  }
}

}  // namespace palp::config

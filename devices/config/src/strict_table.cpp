#include "palp/config/strict_table.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"

namespace palp::config {

using core::ConfigError;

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

std::string shown_value(const toml::node& n) {
  if (const auto s = n.value_exact<std::string>()) return fmt::format("\"{}\"", *s);
  if (const auto i = n.value_exact<std::int64_t>()) return fmt::format("{}", *i);
  if (const auto d = n.value_exact<double>()) return fmt::format("{:g}", *d);
  if (const auto b = n.value_exact<bool>()) return *b ? "true" : "false";
  return type_name(n);
}

StrictTable::StrictTable(const toml::table* table, const KeyTable& keys)
    : StrictTable(table, keys, std::string(keys.name)) {}

StrictTable::StrictTable(const toml::table* table, const KeyTable& keys, std::string prefix)
    : table_(table), keys_(&keys), prefix_(std::move(prefix)) {}

std::string StrictTable::key(std::string_view name) const { return dotted(prefix_, name); }
std::string StrictTable::key(const Key& k) const { return key(k.name); }

const Key& StrictTable::listed(const Key& k) const { return keys_->at(k.name); }

bool StrictTable::has(const Key& k) const { return table_ && table_->contains(listed(k).name); }

const toml::node* StrictTable::node(const Key& k) {
  const Key& l = listed(k);
  return table_ ? table_->get(l.name) : nullptr;
}

std::string StrictTable::wrong_type(const std::string& expected, const std::string& found) {
  return fmt::format("must be {}, got {}", expected, found);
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
  if (!std::isfinite(v)) throw ConfigError(full_key, fmt::format("must be a finite number, got {:g}", v));
  return v;
}

void StrictTable::check_range(const Key& k, double v, const std::string& full_key) const {
  if (k.range_checked_on_read && !k.range.contains(v)) throw ConfigError(full_key, k.range.refusal(v));
}

std::optional<double> StrictTable::number(const Key& k) {
  const toml::node* n = node(k);
  if (!n) return std::nullopt;
  const double v = to_number(*n, key(k));
  check_range(k, v, key(k));
  return v;
}

double StrictTable::value(const Key& k) {
  if (std::isnan(k.fallback)) return required_number(k);
  return number(k).value_or(k.fallback);
}

double StrictTable::required_number(const Key& k) {
  const auto v = number(k);
  if (!v) throw ConfigError(key(k), "required key is missing");
  return *v;
}

std::optional<std::int64_t> StrictTable::int64(const Key& k) {
  const toml::node* n = node(k);
  if (!n) return std::nullopt;
  const auto v = n->value_exact<std::int64_t>();
  if (!v) throw ConfigError(key(k), wrong_type("an integer", type_name(*n)));
  if (k.range_checked_on_read && k.range.bounded() && !k.range.contains(static_cast<double>(*v))) {
    throw ConfigError(key(k),
                      fmt::format("must be in [{}, {}], got {}", static_cast<std::int64_t>(k.range.lo),
                                  static_cast<std::int64_t>(k.range.hi), *v));
  }
  return *v;
}

std::optional<int> StrictTable::integer(const Key& k) {
  const auto v = int64(k);
  if (!v) return std::nullopt;
  return static_cast<int>(*v);
}

int StrictTable::integer_value(const Key& k) {
  if (std::isnan(k.fallback)) {
    const auto v = integer(k);
    if (!v) throw ConfigError(key(k), "required key is missing");
    return *v;
  }
  return integer(k).value_or(static_cast<int>(k.fallback));
}

std::optional<bool> StrictTable::boolean(const Key& k) {
  const toml::node* n = node(k);
  if (!n) return std::nullopt;
  const auto v = n->value_exact<bool>();
  if (!v) throw ConfigError(key(k), wrong_type("true or false", type_name(*n)));
  return *v;
}

std::optional<std::string> StrictTable::string(const Key& k) {
  const toml::node* n = node(k);
  if (!n) return std::nullopt;
  const auto v = n->value_exact<std::string>();
  if (!v) throw ConfigError(key(k), wrong_type("a string", type_name(*n)));
  return *v;
}

std::string StrictTable::string_value(const Key& k) {
  return string(k).value_or(std::string(listed(k).text_fallback()));
}

std::string StrictTable::choice(const Key& k) {
  const Key& l = listed(k);
  const std::string v = string_value(l);
  for (const auto& c : l.choices) {
    if (c == v) return v;
  }
  std::string list;
  for (const auto& c : l.choices) list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", c);
  throw ConfigError(key(l), fmt::format("must be one of {}, got \"{}\"", list, v));
}

template <std::size_t N>
std::optional<std::array<double, N>> StrictTable::numbers(const Key& k) {
  const toml::node* n = node(k);
  if (!n) return std::nullopt;
  const std::string expected = fmt::format("an array of {} numbers", N);
  const auto* arr = n->as_array();
  if (!arr) throw ConfigError(key(k), wrong_type(expected, type_name(*n)));
  if (arr->size() != N)
    throw ConfigError(
        key(k), wrong_type(expected, fmt::format("{} element{}", arr->size(), arr->size() == 1 ? "" : "s")));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    const std::string element = fmt::format("{}[{}]", key(k), i);
    out[i] = to_number(*arr->get(i), element);
    check_range(k, out[i], element);
  }
  return out;
}

template <std::size_t N>
std::array<double, N> StrictTable::required_numbers(const Key& k) {
  const auto v = numbers<N>(k);
  if (!v) throw ConfigError(key(k), "required key is missing");
  return *v;
}

template std::optional<std::array<double, 2>> StrictTable::numbers<2>(const Key&);
template std::optional<std::array<double, 3>> StrictTable::numbers<3>(const Key&);
template std::array<double, 2> StrictTable::required_numbers<2>(const Key&);
template std::array<double, 3> StrictTable::required_numbers<3>(const Key&);

const toml::table* StrictTable::table(const Key& k) {
  const toml::node* n = node(k);
  if (!n) return nullptr;
  const auto* t = n->as_table();
  if (!t) throw ConfigError(key(k), wrong_type("a table", type_name(*n)));
  return t;
}

void StrictTable::finish() const {
  if (!table_) return;
  for (auto&& [k, v] : *table_) {
    if (!keys_->find(k.str())) throw ConfigError(key(k.str()), "unknown key");
  }
}

}  // namespace palp::config

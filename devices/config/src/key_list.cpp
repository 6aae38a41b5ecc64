#include "palp/config/key_list.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace palp::config {

namespace {

// Range::any() and the one-sided ranges stand for "no bound" with +-1e300: a bound that
// large is not one a user chose, so a message names it only when a value went past it.
bool unbounded(double b) { return std::abs(b) >= 1e299; }

}  // namespace

bool Range::contains(double v) const {
  const bool above = lo_open ? v > lo : v >= lo;
  const bool below = hi_open ? v < hi : v <= hi;
  return above && below;
}

bool Range::bounded() const { return !unbounded(lo) || !unbounded(hi); }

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

std::string describe(Type type, int size) {
  switch (type) {
    case Type::kNumber: return "number";
    case Type::kInteger: return "integer";
    case Type::kBoolean: return "boolean";
    case Type::kString: return "string";
    case Type::kChoice: return "string";
    case Type::kNumbers: return fmt::format("{} numbers", size);
    case Type::kList: return "array of numbers";
    case Type::kTable: return "table";
    case Type::kTables: return "array of tables";
    case Type::kVariant: return "string or table";
  }
  return "?";
}

std::string dotted(std::string_view table, std::string_view key) {
  if (table.empty()) return std::string(key);
  return fmt::format("{}.{}", table, key);
}

const Key* KeyTable::find(std::string_view key) const {
  for (const Key& k : keys) {
    if (k.name == key) return &k;
  }
  return nullptr;
}

const Key& KeyTable::at(std::string_view key) const {
  if (const Key* k = find(key)) return *k;
  throw std::logic_error(
      fmt::format("configuration reader asks for {}, which is not in its key list", dotted(name, key)));
}

namespace {

std::string cell(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') {
      out += "\\|";
    } else {
      out += c;
    }
  }
  return out;
}

std::string range_text(const Key& k) {
  std::string out;
  const bool numeric = k.type == Type::kNumber || k.type == Type::kInteger || k.type == Type::kNumbers ||
                       k.type == Type::kList;
  if (numeric && k.range.bounded()) out = k.range.describe();
  if (k.type == Type::kChoice) {
    for (const auto& c : k.choices) out += fmt::format("{}\"{}\"", out.empty() ? "" : ", ", c);
  }
  if (!k.range_note.empty()) out += (out.empty() ? "" : "; ") + std::string(k.range_note);
  return out.empty() ? "-" : out;
}

std::string fallback_shown(const Key& k) {
  if (k.type == Type::kBoolean) return k.fallback_bool() ? "true" : "false";
  const std::string one = fmt::format("{:g}", k.fallback);
  if (k.type != Type::kNumbers) return one;
  std::string out = "[";
  for (int i = 0; i < k.size; ++i) out += (i == 0 ? "" : ", ") + one;
  return out + "]";
}

}  // namespace

std::string default_shown(const Key& key) {
  if (!key.has_fallback()) return key.default_text.empty() ? "-" : std::string(key.default_text);
  if (key.default_text.empty()) return fallback_shown(key);
  std::string out(key.default_text);
  if (const auto at = out.find("{}"); at != std::string::npos) out.replace(at, 2, fallback_shown(key));
  return out;
}

std::string reference_markdown(std::string_view title, std::string_view intro,
                               std::span<const KeyTable* const> tables) {
  std::string out = fmt::format("# {}\n\n{}\n", title, intro);
  for (const KeyTable* t : tables) {
    out += t->name.empty() ? fmt::format("\n## The file's root\n\n{}\n\n", t->doc)
                           : fmt::format("\n## `[{}]`\n\n{}\n\n", t->name, t->doc);
    out += "| key | type | unit | range | default | meaning |\n";
    out += "|---|---|---|---|---|---|\n";
    for (const Key& k : t->keys) {
      out += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", k.name, describe(k.type, k.size),
                         cell(k.unit), cell(range_text(k)), cell(default_shown(k)), cell(k.doc));
    }
  }
  return out;
}

}  // namespace palp::config

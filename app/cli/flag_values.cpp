#include "flag_values.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <regex>

#include <fmt/format.h>

#include "palp/core/printable_text.hpp"

namespace palp::cli {
namespace {

bool is_decimal(const std::string& text) {
  static const std::regex kDecimal(R"([+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?)");
  return std::regex_match(text, kDecimal);
}

bool is_integer(const std::string& text) {
  static const std::regex kInteger(R"([+-]?[0-9]+)");
  return std::regex_match(text, kInteger);
}

}  // namespace

std::optional<double> parse_decimal(const std::string& text) {
  if (!is_decimal(text)) return std::nullopt;
  errno = 0;
  const double v = std::strtod(text.c_str(), nullptr);
  if (errno == ERANGE || !std::isfinite(v)) return std::nullopt;
  return v;
}

CLI::Validator decimal_in(double lo, double hi) {
  const std::string range = fmt::format("[{:g}, {:g}]", lo, hi);
  return CLI::Validator(
      [lo, hi, range](const std::string& text) -> std::string {
        const std::string shown = core::printable(text);
        const auto v = parse_decimal(text);
        if (!v) return fmt::format("must be a finite decimal number in {}, got '{}'", range, shown);
        if (*v < lo || *v > hi) return fmt::format("must be in {}, got '{}'", range, shown);
        return {};
      },
      "NUMBER in " + range);
}

CLI::Validator integer_in(long long lo, long long hi) {
  const std::string range = fmt::format("[{}, {}]", lo, hi);
  return CLI::Validator(
      [lo, hi, range](const std::string& text) -> std::string {
        const std::string shown = core::printable(text);
        if (!is_integer(text)) return fmt::format("must be a decimal integer in {}, got '{}'", range, shown);
        errno = 0;
        const long long v = std::strtoll(text.c_str(), nullptr, 10);
        if (errno == ERANGE || v < lo || v > hi) return fmt::format("must be in {}, got '{}'", range, shown);
        return {};
      },
      "INT in " + range);
}

std::string control_character_problem(const std::string& text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const std::string_view rest(text.data() + i, std::min<std::size_t>(2, text.size() - i));
    // One character at a time: a C1 control is two bytes (C2 80..9F).
    const std::string_view one = static_cast<unsigned char>(text[i]) == 0xc2 ? rest : rest.substr(0, 1);
    if (core::has_control_character(one)) {
      return fmt::format("must not contain a control character ({} at byte {}), got '{}'",
                         core::printable(one), i, core::printable(text));
    }
  }
  return {};
}

CLI::Validator plain_name() {
  return CLI::Validator([](const std::string& text) { return control_character_problem(text); }, "NAME");
}

}  // namespace palp::cli

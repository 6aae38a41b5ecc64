#pragma once
// Strict checks of flag values, for the flags whose value is measured or stored (calibrate,
// register). CLI11 alone reads "0x10" as 16 and "nan" as a number that every range check
// passes; these take only what a person writes as a decimal number, and names without
// control characters (which would be stored and printed raw).

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace palp::cli {

// `text` as a finite decimal number (as decimal_in() takes it), or nothing.
std::optional<double> parse_decimal(const std::string& text);

// A decimal number (digits, optional sign, point and exponent: "2", "-0.5", "1e3") that is
// finite and within [lo, hi]. Refused: hexadecimal, "nan", "inf", trailing text.
CLI::Validator decimal_in(double lo, double hi);

// A decimal integer within [lo, hi] (no "0x10", no "1e3").
CLI::Validator integer_in(long long lo, long long hi);

// A name with no control character (C0, DEL, C1); refused with the first one's code and byte.
CLI::Validator plain_name();

// The same test for a name that comes from elsewhere: "" when fine, else why not.
std::string control_character_problem(const std::string& text);

}  // namespace palp::cli

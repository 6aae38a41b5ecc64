#pragma once
// Bad configuration or arguments: thrown with the offending key and value, so the
// program can say exactly what to fix (exit code 2). Both are kept printable (control
// characters and NUL escaped, printable_text.hpp): a key or value may come from the user.

#include <stdexcept>
#include <string>

#include "palp/core/printable_text.hpp"

namespace palp::core {

class ConfigError : public std::invalid_argument {
 public:
  ConfigError(const std::string& key, const std::string& reason)
      : std::invalid_argument(printable(key) + ": " + printable(reason)),
        key_(printable(key)),
        reason_(printable(reason)) {}
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string key_;
  std::string reason_;
};

}  // namespace palp::core

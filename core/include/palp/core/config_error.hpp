#pragma once
// Bad configuration or arguments: thrown with the offending key and value, so the
// program can say exactly what to fix (exit code 2).

#include <stdexcept>
#include <string>

namespace palp::core {

class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string key, std::string reason)
      : std::invalid_argument(key + ": " + reason), key_(std::move(key)), reason_(std::move(reason)) {}
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string key_;
  std::string reason_;
};

}  // namespace palp::core

#pragma once
// The one entry point of every configuration file (a scan configuration, a validation plan,
// the simulator's world, the configurations compare generates): parse_toml(text, source).
// A syntax error throws core::ConfigError keyed "source:line:column" ("TOML syntax error:
// ..."); every other error of a reader is keyed by the full dotted key and reads
// "dotted.key: message, got value".

#include <memory>
#include <string>

namespace palp::config {

// A parsed TOML file (its tree is for the readers: toml_document.hpp). Cheap to copy.
class Document {
 public:
  struct Tree;
  const std::string& text() const { return *text_; }
  const std::string& source() const { return *source_; }
  const Tree& tree() const { return *tree_; }

 private:
  friend Document parse_toml(std::string text, std::string source);
  std::shared_ptr<const std::string> text_;
  std::shared_ptr<const std::string> source_;
  std::shared_ptr<const Tree> tree_;
};

// Throws core::ConfigError("<source>:<line>:<column>", "TOML syntax error: <what>").
Document parse_toml(std::string text, std::string source);

}  // namespace palp::config

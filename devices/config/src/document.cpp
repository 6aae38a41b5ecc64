#include "palp/config/document.hpp"

#include <fmt/format.h>

#include "palp/config/toml_document.hpp"
#include "palp/core/config_error.hpp"

namespace palp::config {

Document parse_toml(std::string text, std::string source) {
  auto tree = std::make_shared<Document::Tree>();
  try {
    tree->root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw core::ConfigError(fmt::format("{}:{}:{}", source, where.line, where.column),
                            fmt::format("TOML syntax error: {}", e.description()));
  }
  Document d;
  d.text_ = std::make_shared<const std::string>(std::move(text));
  d.source_ = std::make_shared<const std::string>(std::move(source));
  d.tree_ = std::move(tree);
  return d;
}

}  // namespace palp::config

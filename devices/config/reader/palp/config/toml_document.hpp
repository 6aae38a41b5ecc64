#pragma once
// The parsed tree of a Document (document.hpp), for the readers (palp::config_reader only).

#include <toml++/toml.h>

#include "palp/config/document.hpp"

namespace palp::config {

struct Document::Tree {
  toml::table root;
};

inline const toml::table& toml_root(const Document& document) { return document.tree().root; }

// A sub-table of the root by name; nullptr when absent.
inline const toml::table* toml_table(const Document& document, const char* name) {
  return toml_root(document)[name].as_table();
}

}  // namespace palp::config

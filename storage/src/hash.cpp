#include "palp/storage/hash.hpp"

#include <fmt/format.h>

namespace palp::storage {

std::uint64_t fnv1a64(std::string_view bytes) {
  // FNV-1a, 64-bit offset basis and prime (Fowler, Noll, Vo).
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string config_hash(std::string_view config_text) {
  return fmt::format("fnv1a64:{:016x}", fnv1a64(config_text));
}

}  // namespace palp::storage

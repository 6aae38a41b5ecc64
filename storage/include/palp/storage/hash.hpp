#pragma once
// Fingerprint of a scan's configuration text, stored with the scan so two scans can be
// compared at a glance: "fnv1a64:" followed by the 16 lowercase hex digits of the
// 64-bit FNV-1a hash of the exact bytes. Not cryptographic: it detects edits and
// accidental differences, not tampering.

#include <cstdint>
#include <string>
#include <string_view>

namespace palp::storage {

std::uint64_t fnv1a64(std::string_view bytes);
std::string config_hash(std::string_view config_text);

}  // namespace palp::storage

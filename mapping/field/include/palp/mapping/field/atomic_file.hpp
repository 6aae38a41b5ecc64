#pragma once
// Files written whole or not at all. The bytes go to a temporary file beside the target (the
// same folder, so that the rename stays on one file system), which replaces the target only
// once it is complete and closed. A full disk, a read-only folder or any other failure leaves
// the target as it was and removes the temporary file.

#include <filesystem>
#include <string_view>

namespace palp::field::detail {

// Throws std::runtime_error "cannot write <what> <path>: <reason>".
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes, std::string_view what);

}  // namespace palp::field::detail

#pragma once
// Checks made before a command that writes files starts its work, so that a path that cannot
// be written is a bad argument (exit 2, nothing written) rather than a failure at the end.

#include <filesystem>
#include <string>

namespace palp::cli {

// Throws UsageError naming `flag` unless `file`'s folder exists, is a folder and can be
// written, and `file` is not itself a folder.
void check_output_file(const std::string& flag, const std::filesystem::path& file);

}  // namespace palp::cli

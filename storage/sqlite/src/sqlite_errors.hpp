#pragma once
// Turns SQLiteCpp exceptions into StorageError with a kind, the codes and the file.

#include <string>

#include <SQLiteCpp/Exception.h>

#include "palp/storage/storage_error.hpp"

namespace palp::storage::detail {

StorageError::Kind kind_from_sqlite(int code, int extended_code);

[[noreturn]] void rethrow_sqlite(const SQLite::Exception& e, const std::string& path,
                                 const std::string& doing);

}  // namespace palp::storage::detail

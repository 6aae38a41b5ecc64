#pragma once
// The console's token: what a usable one is, and a strong one made from the OS's random source.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace palp::console {

inline constexpr std::size_t kMinTokenChars = 16;

// Why `token` will not do to guard a console (fewer than kMinTokenChars characters; a space, a
// control or non-ASCII byte, or one of ; , " \ that a cookie cannot carry), or nullopt.
std::optional<std::string> token_weakness(std::string_view token);

// 32 bytes of getrandom(2) as unpadded base64url: 43 characters, 256 bits, safe in a URL and
// a cookie. Throws std::system_error when the OS has no random bytes to give.
std::string generate_token();

}  // namespace palp::console

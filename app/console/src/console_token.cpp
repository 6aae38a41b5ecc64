#include "palp/console/console_token.hpp"

#include <sys/random.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <system_error>

#include <fmt/format.h>

namespace palp::console {

std::optional<std::string> token_weakness(std::string_view token) {
  const auto bad = std::find_if(token.begin(), token.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u <= 0x20 || u >= 0x7f || c == ';' || c == ',' || c == '"' || c == '\\';
  });
  if (bad != token.end()) {
    // A cookie cannot carry ; , " or \ and a URL or a shell mangles spaces and control bytes.
    return fmt::format("has a space, control character or one of ; , \" \\ (byte 0x{:02x} at {})",
                       static_cast<unsigned char>(*bad), bad - token.begin());
  }
  if (token.size() < kMinTokenChars)
    return fmt::format("has {} characters, fewer than {}", token.size(), kMinTokenChars);
  return std::nullopt;
}

std::string generate_token() {
  std::array<unsigned char, 32> bytes{};
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::getrandom(bytes.data() + got, bytes.size() - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::system_error(errno, std::generic_category(), "getrandom");
    }
    got += static_cast<std::size_t>(n);
  }
  constexpr std::string_view kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  std::string out;
  std::uint32_t bits = 0;
  int held = 0;
  for (const unsigned char b : bytes) {
    bits = (bits << 8) | b;
    held += 8;
    while (held >= 6) {
      held -= 6;
      out += kAlphabet[(bits >> held) & 0x3f];
    }
  }
  if (held > 0) out += kAlphabet[(bits << (6 - held)) & 0x3f];
  return out;
}

}  // namespace palp::console

// `palpate serve`'s flags that are refused before anything is served: a weak token (from
// --token or PALPATE_TOKEN) and a bad --allow-host exit 2 naming the flag; --token-generate
// prints a strong token and exits 0.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <string>

#include "test_cli_scan_support.hpp"

namespace palp::cli {
namespace {

using ::testing::HasSubstr;
using testing::run_cli;

// PALPATE_TOKEN set for the scope of a test, and unset after.
class TokenVariable {
 public:
  explicit TokenVariable(const char* value) { ::setenv("PALPATE_TOKEN", value, 1); }
  ~TokenVariable() { ::unsetenv("PALPATE_TOKEN"); }
  TokenVariable(const TokenVariable&) = delete;
  TokenVariable& operator=(const TokenVariable&) = delete;
};

TEST(CliServe, AWeakTokenExits2NamingWhereItCameFrom) {
  testing::ScratchDir dir;
  const std::string db = dir.file("console.db");
  for (const std::string weak : {" ", "a", "0123456789abcde", "0123456789 abcdef"}) {
    const auto r = run_cli({"serve", "--db", db, "--listen", "127.0.0.1:0", "--token", weak});
    EXPECT_EQ(r.code, 2) << "'" << weak << "'";
    EXPECT_THAT(r.err, HasSubstr("--token"));
    EXPECT_THAT(r.err, HasSubstr("--token-generate"));
  }
  TokenVariable variable(" ");
  const auto r = run_cli({"serve", "--db", db, "--listen", "127.0.0.1:0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("PALPATE_TOKEN"));
}

TEST(CliServe, ABadAllowedHostExits2) {
  testing::ScratchDir dir;
  const auto r = run_cli(
      {"serve", "--db", dir.file("console.db"), "--listen", "127.0.0.1:0", "--allow-host", "lab pc:8080"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--allow-host"));
}

TEST(CliServe, TokenGeneratePrintsAStrongUrlSafeTokenEachTimeAnew) {
  std::set<std::string> seen;
  for (int i = 0; i < 3; ++i) {
    const auto r = run_cli({"serve", "--token-generate"});
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_FALSE(r.out.empty());
    EXPECT_EQ(r.out.back(), '\n');
    const std::string token = r.out.substr(0, r.out.size() - 1);
    EXPECT_GE(token.size(), 22u) << "128 bits at 6 a character";
    EXPECT_EQ(token.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_"),
              std::string::npos)
        << token;
    seen.insert(token);
  }
  EXPECT_EQ(seen.size(), 3u);
}

}  // namespace
}  // namespace palp::cli

// The console drives its rig under the rig lock like any palpate process: while another
// process drives the rig, a scan start is refused with 409 naming that process, and no device
// is so much as connected to.

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/console/server.hpp"
#include "palp/devices/rig_lock.hpp"
#include "scoped_lock_dir.hpp"
#include "scratch_dir.hpp"
#include "silent_tcp_device.hpp"

namespace palp::console {
namespace {

using namespace palp::console::testing;
using palp::testing::ScopedLockDir;
using palp::testing::ScratchDir;
using palp::testing::SilentDevice;
using ::testing::HasSubstr;

using ::palp::testing::read_fixture;

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(ConsoleRigLock, AScanStartWhileAnotherProcessDrivesTheRigIs409NamingIt) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  SilentDevice stage, actuators, loadcells;
  ASSERT_NE(stage.port(), 0);
  std::vector<devices::RigLock> held;
  for (SilentDevice* d : {&stage, &actuators, &loadcells}) {
    auto lock =
        devices::RigLock::acquire(devices::RigLock::tcp_key("127.0.0.1", d->port()), "test", d->uri());
    ASSERT_TRUE(lock);
    held.push_back(std::move(*lock));
  }
  std::string config = read_fixture("test_one_ball.toml");
  config = replace_once(config, "stage = \"sim\"", "stage = \"" + stage.uri() + "\"");
  config = replace_once(config, "actuators = \"sim\"", "actuators = \"" + actuators.uri() + "\"");
  config = replace_once(config, "loadcells = \"sim\"", "loadcells = \"" + loadcells.uri() + "\"");
  { std::ofstream(dir.file("rig.toml")) << config; }
  ServerOptions o;
  o.db_path = dir.file("console.db");
  o.listen = {"127.0.0.1", 0};
  o.software_version = "test";
  o.rig_config_path = dir.file("rig.toml");
  Server server(o);
  const Reply r = post(server.port(), "/api/scans", config);
  EXPECT_EQ(r.status, 409) << r.body;
  EXPECT_THAT(r.body, HasSubstr("in use"));
  EXPECT_THAT(r.body, HasSubstr("pid " + std::to_string(::getpid())));
  for (SilentDevice* d : {&stage, &actuators, &loadcells})
    EXPECT_FALSE(d->connected()) << "the console connected to " << d->uri();
}

}  // namespace
}  // namespace palp::console

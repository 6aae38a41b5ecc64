// What a console scan may connect to: the simulator and the rig its operator started it with
// (--config, the --configs files), nothing a pasted configuration names besides. Refusals come
// before anything connects, so a listening socket named by a refused configuration sees nobody.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "http_client.hpp"
#include "listening_socket.hpp"
#include "palp/console/rig_allowlist.hpp"
#include "palp/console/scan_controller.hpp"
#include "palp/console/server.hpp"
#include "scratch_dir.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using namespace palp::console::testing;
using palp::testing::ListeningSocket;
using palp::testing::ScratchDir;
using ::testing::HasSubstr;

using ::palp::testing::read_fixture;

void replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

// The one-ball scan with its three devices at these URIs (the [simulator] table gives the
// stage's travel and the load cells' calibration).
std::string config_with_devices(const std::string& stage, const std::string& actuators,
                                const std::string& loadcells) {
  std::string text = read_fixture("test_one_ball.toml");
  replace(text, "stage = \"sim\"", "stage = \"" + stage + "\"");
  replace(text, "actuators = \"sim\"", "actuators = \"" + actuators + "\"");
  replace(text, "loadcells = \"sim\"", "loadcells = \"" + loadcells + "\"");
  return text;
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

ServerOptions options_for(const ScratchDir& dir) {
  ServerOptions o;
  o.db_path = dir.file("console.db");
  o.listen = {"127.0.0.1", 0};
  o.software_version = "test";
  return o;
}

TEST(SecConsoleDevices, APostedConfigNamingAnotherDeviceIsRefusedBeforeAnythingConnects) {
  ScratchDir dir;
  Server server(options_for(dir));
  ListeningSocket stage;
  ListeningSocket actuators;
  ListeningSocket loadcells;
  const Reply r =
      post(server.port(), "/api/scans", config_with_devices(stage.uri(), actuators.uri(), loadcells.uri()));
  EXPECT_EQ(r.status, 403) << r.body;
  const json body = json::parse(r.body);
  EXPECT_EQ(body.value("key", ""), "devices.stage") << r.body;
  EXPECT_THAT(body.value("error", ""), HasSubstr("devices.stage"));
  EXPECT_THAT(body.value("error", ""), HasSubstr(stage.uri()));
  // Nothing connected to any of them, nothing was sent, no scan was recorded.
  EXPECT_FALSE(stage.connection_pending());
  EXPECT_FALSE(actuators.connection_pending());
  EXPECT_FALSE(loadcells.connection_pending());
  EXPECT_EQ(stage.accept_and_read(), std::nullopt);
  EXPECT_TRUE(json::parse(get(server.port(), "/api/scans").body)["scans"].empty());

  // The in-process simulator is always allowed.
  const Reply sim = post(server.port(), "/api/scans", read_fixture("test_one_ball.toml"));
  EXPECT_EQ(sim.status, 201) << sim.body;
}

TEST(SecConsoleDevices, TheDevicesOfConfigAndOfTheConfigsFolderAreAllowed) {
  ScratchDir dir;
  ListeningSocket started_stage, started_actuators, started_loadcells;
  ListeningSocket folder_stage, folder_actuators, folder_loadcells;
  const std::string started =
      config_with_devices(started_stage.uri(), started_actuators.uri(), started_loadcells.uri());
  const std::string in_folder =
      config_with_devices(folder_stage.uri(), folder_actuators.uri(), folder_loadcells.uri());
  write_file(dir.file("rig.toml"), started);
  std::filesystem::create_directories(dir.file("configs"));
  write_file(std::filesystem::path(dir.file("configs")) / "other_rig.toml", in_folder);

  ServerOptions o = options_for(dir);
  o.rig_config_path = dir.file("rig.toml");
  o.configs_dir = dir.file("configs");
  Server server(o);

  // Allowed: the scan tries its devices (these sockets never answer, so it fails with 502
  // naming the device) and the device sees the driver's status query.
  const Reply folder = post(server.port(), "/api/scans", in_folder);
  EXPECT_EQ(folder.status, 502) << folder.body;
  const auto sent = folder_stage.accept_and_read();
  ASSERT_TRUE(sent.has_value()) << "the allowed stage saw no connection";
  EXPECT_THAT(*sent, HasSubstr("?"));

  const Reply again = post(server.port(), "/api/scans", started);
  EXPECT_EQ(again.status, 502) << again.body;
  EXPECT_TRUE(started_stage.connection_pending());

  // A device of the rig in another role is not allowed: the stage's port as the load cells.
  const Reply swapped =
      post(server.port(), "/api/scans",
           config_with_devices(folder_stage.uri(), folder_actuators.uri(), started_stage.uri()));
  EXPECT_EQ(swapped.status, 403) << swapped.body;
  EXPECT_EQ(json::parse(swapped.body).value("key", ""), "devices.loadcells") << swapped.body;
}

scan::ScanConfig parsed(const std::string& stage, const std::string& actuators,
                        const std::string& loadcells) {
  return scan::parse_scan_config(config_with_devices(stage, actuators, loadcells), "test");
}

TEST(SecConsoleDevices, ADeviceIsKnownByWhatItReachesNotByItsOptions) {
  const RigAllowlist allowed(
      parsed("serial:///dev/ttyUSB0?baud=115200", "tcp://127.0.0.1:5001", "tcp://127.0.0.1:5002"),
      ConfigFolder());
  EXPECT_NO_THROW(allowed.check(
      parsed("serial:///dev/ttyUSB0?baud=9600&flow=none", "tcp://127.0.0.1:5001", "tcp://127.0.0.1:5002")
          .devices));
  try {
    allowed.check(parsed("serial:///dev/ttyUSB0", "tcp://127.0.0.1:5001", "tcp://127.0.0.1:5003").devices);
    ADD_FAILURE() << "another load-cell port was allowed";
  } catch (const ControlError& e) {
    EXPECT_EQ(e.http_status(), 403);
    EXPECT_EQ(e.key(), "devices.loadcells");
    EXPECT_THAT(e.what(), HasSubstr("tcp://127.0.0.1:5003"));
  }
  EXPECT_NO_THROW(
      RigAllowlist().check(scan::parse_scan_config(read_fixture("test_one_ball.toml"), "t").devices));
}

}  // namespace
}  // namespace palp::console

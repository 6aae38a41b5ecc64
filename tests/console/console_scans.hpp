#pragma once
// Scans run through a test's console server: its options (a database in the test's scratch
// folder, a port the OS picks) and waits on what the API shows of a scan.

#include <chrono>
#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "http_client.hpp"
#include "palp/console/server.hpp"
#include "scratch_dir.hpp"
#include "wait_until.hpp"

namespace palp::console::testing {

inline ServerOptions options_for(const palp::testing::ScratchDir& dir, const std::string& token = {}) {
  ServerOptions o;
  o.db_path = dir.file("console.db");
  o.listen = {"127.0.0.1", 0};
  o.token = token;
  o.software_version = "test";
  return o;
}

// Polls GET /api/scans/ID until its status is `status` (or the deadline). "complete" means
// with its maps made and the rig free again: a curve scan stores its modulus map after its
// stiffness map, and the console starts the next scan only then.
inline nlohmann::json wait_for_status(std::uint16_t port, std::int64_t id, const std::string& status,
                                      std::chrono::seconds deadline = std::chrono::seconds(120)) {
  nlohmann::json scan;
  const bool became = palp::testing::wait_until(
      [&] {
        const Reply r = get(port, "/api/scans/" + std::to_string(id));
        if (r.status != 200) return false;
        scan = nlohmann::json::parse(r.body);
        if (scan["scan"]["status"] != status) return false;
        if (status != "complete") return true;
        const Reply rig = get(port, "/api/rig");
        return !scan["maps"].empty() && rig.status == 200 &&
               nlohmann::json::parse(rig.body)["scan_id"].is_null();
      },
      deadline, std::chrono::milliseconds(50));
  if (!became) ADD_FAILURE() << "scan " << id << " never became " << status << ": " << scan.dump();
  return scan;
}

// Starts the scan of `config` and waits until it is complete; its id (0 when it did not start).
inline std::int64_t run_to_completion(std::uint16_t port, const std::string& config) {
  const Reply started = post(port, "/api/scans", config);
  EXPECT_EQ(started.status, 201) << started.body;
  if (started.status != 201) return 0;
  const std::int64_t id = nlohmann::json::parse(started.body)["id"];
  wait_for_status(port, id, "complete");
  return id;
}

}  // namespace palp::console::testing

// What the CLI and the comparison do before a session: the sequence, the probing configuration
// (given or "auto") and the scan's row.

#include <string>

#include <gtest/gtest.h>

#include "palp/core/notation.hpp"
#include "palp/mapping/scan/plan/auto_configuration.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_adaptive_session_support.hpp"

namespace palp::scan {
namespace {

using adaptive_testing::read_fixture;
using adaptive_testing::ScratchFolder;

TEST(ScanStart, RasterSequenceAndTheConfiguredConfiguration) {
  const ScanConfig config = parse_scan_config(read_fixture("test_one_ball.toml"), "test_one_ball.toml");
  ASSERT_TRUE(config.robot.configuration);
  const ScanStart start = prepare_scan(config);
  ASSERT_NE(start.sequence, nullptr);
  EXPECT_EQ(start.sequence->planned_points(), config.region.nx() * config.region.ny());
  EXPECT_EQ(start.psi.theta_L_rad, config.robot.configuration->theta_L_rad);
  EXPECT_EQ(start.psi.delta_rad, config.robot.configuration->delta_rad);
}

TEST(ScanStart, AutoIsTheBestSensingConfiguration) {
  std::string text = read_fixture("test_one_ball.toml");
  const std::string held = "[robot.configuration]";
  const std::size_t from = text.find(held);
  ASSERT_NE(from, std::string::npos);
  text.erase(from, text.find("[region]") - from);  // no table: "auto"
  const ScanConfig config = parse_scan_config(text, "test_one_ball.toml, auto");
  ASSERT_FALSE(config.robot.configuration);
  const core::Configuration best =
      best_sensing_configuration(config.robot.parameters, config.geometry.contact_normal_B);
  const core::Configuration psi = choose_probing_configuration(config);
  EXPECT_EQ(psi.theta_L_rad, best.theta_L_rad);
  EXPECT_EQ(psi.delta_rad, best.delta_rad);
}

TEST(ScanStart, RowRecordsTheConfigAndThePlannedPoints) {
  ScratchFolder folder;
  storage::Database db = storage::Database::open(folder.path() / "start.db");
  storage::Repository repo(db);
  const ScanConfig config = parse_scan_config(read_fixture("adaptive_small_phantom.toml"), "small");
  const ScanStart start = prepare_scan(config);
  const std::int64_t id = create_scan_row(repo, config, *start.sequence, "9.9.9");
  const auto scan = repo.get_scan(id);
  ASSERT_TRUE(scan);
  EXPECT_EQ(scan->status, storage::ScanStatus::kRunning);
  EXPECT_FALSE(config.scan.rig.empty());
  EXPECT_EQ(scan->rig, config.scan.rig);
  EXPECT_EQ(scan->operator_name, config.scan.operator_name);
  EXPECT_EQ(scan->sample_name, config.scan.sample_name);
  EXPECT_EQ(scan->notes, config.scan.notes);
  EXPECT_EQ(scan->strategy, "adaptive");
  EXPECT_EQ(scan->config_text, config.text);
  EXPECT_EQ(scan->software_version, "9.9.9");
  EXPECT_EQ(scan->planned_points, start.sequence->planned_points());
}

}  // namespace
}  // namespace palp::scan

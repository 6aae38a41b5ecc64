#pragma once
// One full simulated scan of a fixture, the way `palpate scan` runs it (config, in-process
// simulator, scan database, session, make_scan_map at the end), keeping the simulator's ground
// truth: each ball's centre in STAGE coordinates (World::inclusion_stage_xy_mm, read with the
// robot in its probing configuration; the sample frame is mirrored relative to the stage, so
// the fixture's sample x is not the map's x) and diameter.

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "map_report.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/plan/sequence_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_cli_scan_support.hpp"  // ScratchDir

namespace palp::cli::testing {

struct Ball {
  Eigen::Vector2d stage_xy_mm;
  double diameter_mm = 0.0;
};

struct SimulatedScan {
  std::int64_t scan_id = 0;
  scan::ScanEnd end = scan::ScanEnd::kComplete;
  std::vector<Ball> balls;  // in the fixture's order
  scan::MapReport map;
};

// Runs `fixture` (a file in PALP_FIXTURES_DIR) into a new database `db` and writes the map to
// `image`.
inline SimulatedScan run_simulated_scan(const std::string& fixture, const std::filesystem::path& db,
                                        const std::filesystem::path& image) {
  const scan::ScanConfig config = scan::load_scan_config(::palp::testing::fixture_path(fixture));
  const scan::ScanPlan plan = scan::plan_scan(config);
  if (!config.robot.configuration)
    throw std::runtime_error(fixture + ": the acceptance fixtures fix the configuration");
  SimulatedScan result;
  storage::Database database = storage::Database::open(db.string());
  storage::Repository repo(database);
  {
    auto opened = rig::open_rig(config);
    if (!opened) throw std::runtime_error("open_rig: " + opened.error().describe());
    storage::NewScan scan;
    scan.sample_name = config.scan.sample_name;
    scan.strategy = scan::to_string(config.scan.strategy);
    scan.config_text = config.text;
    scan.software_version = "acceptance";
    scan.planned_points = static_cast<std::int64_t>(plan.points.size());
    result.scan_id = repo.create_scan(scan);
    scan::ScanStart start = scan::prepare_scan(config);
    const std::atomic<bool> never{false};
    result.end = scan::make_session(config, opened->rig(), repo, result.scan_id)->run(start, never).end;
    // After the scan the robot holds the probing configuration the map was measured with.
    const auto& world = opened->simulator->world();
    const auto centres = world.inclusion_stage_xy_mm();
    const auto& inclusions = world.phantom().config().inclusions;
    for (std::size_t i = 0; i < centres.size(); ++i)
      result.balls.push_back({centres[i], inclusions[i].diameter_mm});
  }  // the simulator goes before the map is made, as in `palpate scan`
  scan::MapRequest request;
  request.scan_id = result.scan_id;
  request.image = image;
  result.map = scan::make_scan_map(repo, request);
  return result;
}

struct PeakMatch {
  double error_mm = std::numeric_limits<double>::infinity();  // distance to the nearest peak
  double diameter_mm = 0.0;                                   // of that peak
  std::size_t peak = 0;                                       // its index (strongest first)
};

// The nearest peak of each ball.
inline std::vector<PeakMatch> match_balls(const SimulatedScan& scan) {
  std::vector<PeakMatch> out;
  for (const Ball& b : scan.balls) {
    PeakMatch m;
    for (std::size_t i = 0; i < scan.map.peaks.size(); ++i) {
      const auto& p = scan.map.peaks[i];
      const double d = std::hypot(p.x_mm - b.stage_xy_mm.x(), p.y_mm - b.stage_xy_mm.y());
      if (d < m.error_mm) m = {d, p.diameter_mm, i};
    }
    out.push_back(m);
  }
  return out;
}

}  // namespace palp::cli::testing

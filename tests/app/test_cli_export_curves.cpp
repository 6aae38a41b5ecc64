// `palpate export ID --curves`: a scan's force-indentation curves, one row per load-cell
// reading, from a simulated scan that fits its curves.

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_cli_scan_support.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using testing::run_cli;
using testing::ScratchDir;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// The uniform phantom's curve fixture on a 3 x 2 mm corner of its region.
struct CurveScan {
  ScratchDir dir;
  std::string db = dir.file("curves.db");
  CurveScan() {
    std::string text = ::palp::testing::read_fixture("uniform_phantom.toml");
    const std::string from = "size_mm = [80, 25]";
    text.replace(text.find(from), from.size(), "size_mm = [2, 1]");
    const std::string config = dir.file("c.toml");
    std::ofstream(config) << text;
    const auto r = run_cli({"scan", "--config", config, "--db", db, "--quiet", "--no-map"});
    if (r.code != 0) throw std::runtime_error(r.err);
  }
};

TEST(CliExportCurves, CsvHasOneRowPerReadingWithItsIndentation) {
  CurveScan s;
  storage::Database database = storage::Database::open(s.db, {.mode = storage::OpenOptions::Mode::kRead});
  storage::Repository repo(database);
  const auto samples = repo.list_samples(1);
  ASSERT_EQ(samples.size(), 6u);
  std::size_t readings = 0;
  for (const auto& smp : samples) {
    EXPECT_EQ(smp.contact_method, "fit");
    readings += repo.list_curve(smp.id).size();
  }
  ASSERT_GT(readings, 6u * 30u) << "tens of readings a curve";

  const auto r = run_cli({"export", "1", "--curves", "--format", "csv", "--db", s.db});
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream in(r.out);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "sample_id,ix,iy,x_mm,y_mm,z_mm,indentation_mm,time_s,tau_1_g,tau_2_g,tau_3_g,normal_force_n");
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(split(line));
  ASSERT_EQ(rows.size(), readings);
  // Within one curve: time rises, z rises (the stroke presses), and the indentation is z minus
  // the sample's fitted contact, negative before contact and up to past the depth at the end.
  const auto& first = samples.front();
  double previous_time = -1.0;
  double deepest = -1e9;
  double shallowest = 1e9;
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 12u);
    if (std::stoll(row[0]) != first.id) continue;
    const double z = std::stod(row[5]);
    const double indentation = std::stod(row[6]);
    EXPECT_NEAR(indentation, z - first.contact_z_mm, 1e-9);
    EXPECT_GT(std::stod(row[7]), previous_time);
    previous_time = std::stod(row[7]);
    deepest = std::max(deepest, indentation);
    shallowest = std::min(shallowest, indentation);
  }
  EXPECT_LT(shallowest, 0.0) << "the curve starts before contact";
  EXPECT_GT(deepest, first.depth_mm) << "and reaches past the depth";
}

TEST(CliExportCurves, JsonHasTheScanTheColumnsAndTheCurves) {
  CurveScan s;
  const std::string out = s.dir.file("curves.json");
  const auto r = run_cli({"export", "1", "--curves", "--format", "json", "--out", out, "--db", s.db});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("curve readings of scan 1"));
  std::ifstream file(out);
  const json j = json::parse(file);
  EXPECT_EQ(j["scan"]["id"], 1);
  ASSERT_EQ(j["columns"].size(), 12u);
  ASSERT_GT(j["curves"].size(), 6u * 30u);
  const json& reading = j["curves"][0];
  for (const char* key : {"sample_id", "ix", "iy", "x_mm", "y_mm", "z_mm", "indentation_mm", "time_s",
                          "tau_1_g", "tau_2_g", "tau_3_g", "normal_force_n"})
    EXPECT_TRUE(reading.contains(key)) << key;
}

TEST(CliExportCurves, AContinuousScanHasNoProbeCurves) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  {
    storage::Database database = storage::Database::open(db);
    storage::Repository repo(database);
    storage::NewScan scan;
    scan.strategy = "continuous";
    scan.config_text = "a = 1";
    scan.software_version = "test";
    repo.create_scan(scan);
  }
  const auto r = run_cli({"export", "1", "--curves", "--format", "csv", "--db", db});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--curves: scan 1 is continuous"));
  EXPECT_TRUE(r.out.empty());
}

}  // namespace
}  // namespace palp::cli

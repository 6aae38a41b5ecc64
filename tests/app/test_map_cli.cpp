// `palpate map ID`: image and grid files, peaks printed and stored with the scan (listed by
// `palpate show`), --json, and the exit codes of bad arguments and storage failures; and the map
// `palpate scan` makes at the end, as a person would open it. Runs on one full simulated scan of
// the paper phantom (2106 points, about a second on the instant clock).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "palp/mapping/field/colormap.hpp"
#include "palp/mapping/field/heatmap.hpp"
#include "palp/mapping/field/opencv.hpp"
#include "test_cli_scan_support.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using testing::CliResult;
using ::testing::HasSubstr;
using testing::run_cli;
using testing::ScratchDir;

const std::string kFixtures = PALP_FIXTURES_DIR;

class MapCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir;
    scan_ = new CliResult(run_cli({"scan", "--config", kFixtures + "/paper_phantom.toml", "--db", db(),
                                   "--map-out", scan_image(), "--quiet"}));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete scan_;
    dir_ = nullptr;
    scan_ = nullptr;
  }
  void SetUp() override { ASSERT_EQ(scan_->code, 0) << scan_->err; }
  static std::string db() { return dir_->file("scan.db"); }
  static std::string file(const std::string& name) { return dir_->file(name); }
  static std::string scan_image() { return dir_->file("paper_scan.png"); }

  static ScratchDir* dir_;
  static CliResult* scan_;  // the `palpate scan` that made the database
};
ScratchDir* MapCommand::dir_ = nullptr;
CliResult* MapCommand::scan_ = nullptr;

// A bad argument: exit 2, nothing on stdout, the message names `flag`.
void expect_usage_error(const CliResult& r, const std::string& flag) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_THAT(r.err, HasSubstr(flag));
}

double region_stddev(const cv::Mat& image, const cv::Rect& region) {
  cv::Mat gray;
  cv::cvtColor(image(region), gray, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, stddev;
  cv::meanStdDev(gray, mean, stddev);
  return stddev[0];
}

TEST_F(MapCommand, TheScansImageDecodesWithTitleAndColorbar) {
  EXPECT_THAT(scan_->out, HasSubstr("map " + scan_image()));
  const cv::Mat image = cv::imread(scan_image(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << "the PNG decodes";
  // The field of the fixture's region (80 x 25 mm from (10, 10)) at 0.1 mm, laid out as the
  // heatmap lays it out.
  const field::FieldGeometry field{801, 251, 10.0, 10.0, 0.1};
  field::HeatmapOptions options;
  options.title = "any title";
  const field::HeatmapLayout layout = field::heatmap_layout(field, options);
  EXPECT_EQ(image.size(), layout.image);
  EXPECT_GE(image.cols, 1000) << "big enough to read in a paper";
  EXPECT_GT(region_stddev(image, layout.title), 5.0) << "the title band carries text";
  // The colorbar runs through the whole colormap: its high end at the top, its low end at the bottom.
  EXPECT_GT(region_stddev(image, layout.colorbar), 30.0) << "the colorbar carries the colour scale";
  const auto& lut = field::colormap_lut(field::Colormap::viridis);
  const int mid_x = layout.colorbar.x + layout.colorbar.width / 2;
  const cv::Vec3b top = image.at<cv::Vec3b>(layout.colorbar.y + 1, mid_x);
  const cv::Vec3b bottom = image.at<cv::Vec3b>(layout.colorbar.y + layout.colorbar.height - 2, mid_x);
  EXPECT_LT(cv::norm(cv::Vec3d(top) - cv::Vec3d(lut[255])), 20.0) << top;
  EXPECT_LT(cv::norm(cv::Vec3d(bottom) - cv::Vec3d(lut[0])), 20.0) << bottom;
  EXPECT_GT(region_stddev(image, layout.map), 10.0) << "the map is not one flat colour";
}

TEST_F(MapCommand, JsonNamesTheImageAndThePeaksStrongestFirst) {
  const std::string image = file("paper.png");
  const CliResult r = run_cli({"map", "1", "--db", db(), "--out", image, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);  // one object, nothing else on stdout
  EXPECT_EQ(j.at("image").get<std::string>(), image);
  EXPECT_EQ(j.at("scan_id").get<int>(), 1);
  EXPECT_TRUE(std::filesystem::is_regular_file(image));
  // The stiffness map's four files, then the modulus map's and the contact topography's (the
  // fixture fits each probe's curve).
  ASSERT_EQ(j.at("data_files").size(), 12u);
  EXPECT_EQ(j.at("contact").get<std::string>(), "surface")
      << "read at the surface through the fitted contacts";
  const json& modulus = j.at("modulus");
  EXPECT_TRUE(std::filesystem::is_regular_file(modulus.at("image").get<std::string>()));
  EXPECT_NEAR(modulus.at("median_kpa").get<double>(), 90.0, 4.0) << "the simulated silicone is 90 kPa";
  ASSERT_EQ(modulus.at("peaks").size(), 3u) << "the three balls on the modulus map too";
  for (const auto& p : modulus.at("peaks")) EXPECT_GT(p.at("modulus_kpa").get<double>(), 300.0);
  EXPECT_TRUE(std::filesystem::is_regular_file(j.at("contact_image").get<std::string>()));
  for (const auto& f : j.at("data_files")) {
    EXPECT_TRUE(std::filesystem::is_regular_file(f.get<std::string>())) << f;
    EXPECT_GT(std::filesystem::file_size(f.get<std::string>()), 0u) << f;
  }
  const json& peaks = j.at("peaks");
  ASSERT_TRUE(peaks.is_array());
  ASSERT_EQ(peaks.size(), 3u) << "the paper phantom's three balls";
  double previous = 1e300;
  for (const auto& p : peaks) {
    for (const char* key :
         {"x_mm", "y_mm", "stiffness_n_per_mm", "prominence_n_per_mm", "diameter_mm", "area_mm2"}) {
      ASSERT_TRUE(p.contains(key) && p.at(key).is_number()) << key << " in " << p;
    }
    EXPECT_LE(p.at("prominence_n_per_mm").get<double>(), previous);
    previous = p.at("prominence_n_per_mm").get<double>();
    EXPECT_GT(p.at("diameter_mm").get<double>(), 0.0);
    // Inside the scanned region (fixture: origin [10, 10], 80 x 25 mm).
    EXPECT_GE(p.at("x_mm").get<double>(), 10.0);
    EXPECT_LE(p.at("x_mm").get<double>(), 90.0);
    EXPECT_GE(p.at("y_mm").get<double>(), 10.0);
    EXPECT_LE(p.at("y_mm").get<double>(), 35.0);
  }
}

TEST_F(MapCommand, ShowListsTheStoredMapAndItsPeaks) {
  const std::string image = file("for_show.png");
  const CliResult made = run_cli({"map", "1", "--db", db(), "--out", image, "--json"});
  ASSERT_EQ(made.code, 0) << made.err;
  const json map = json::parse(made.out);
  const CliResult shown = run_cli({"show", "1", "--db", db(), "--json"});
  ASSERT_EQ(shown.code, 0) << shown.err;
  const json maps = json::parse(shown.out).at("maps");
  const json* stored = nullptr;
  for (const auto& m : maps) {
    if (m.at("id") == map.at("map_id")) stored = &m;
  }
  ASSERT_NE(stored, nullptr) << maps;
  EXPECT_EQ(stored->at("image").get<std::string>(), image);
  EXPECT_DOUBLE_EQ(stored->at("resolution_mm").get<double>(), 0.1);
  ASSERT_EQ(stored->at("peaks").size(), map.at("peaks").size());
  for (std::size_t i = 0; i < map.at("peaks").size(); ++i) {
    const auto& a = map.at("peaks")[i];
    const auto& b = stored->at("peaks")[i];
    EXPECT_EQ(b.at("rank").get<int>(), static_cast<int>(i) + 1);
    EXPECT_DOUBLE_EQ(a.at("x_mm").get<double>(), b.at("x_mm").get<double>());
    EXPECT_DOUBLE_EQ(a.at("y_mm").get<double>(), b.at("y_mm").get<double>());
    EXPECT_DOUBLE_EQ(a.at("diameter_mm").get<double>(), b.at("diameter_mm").get<double>());
  }
  // The text listing names the map's image and a line per peak.
  const CliResult text = run_cli({"show", "1", "--db", db()});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr(image));
  EXPECT_THAT(text.out, HasSubstr("peak 1"));
}

TEST_F(MapCommand, TextListsThePeaksAndDefaultsTheImageBesideTheDatabase) {
  const CliResult r = run_cli({"map", "1", "--db", db()});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string image = (std::filesystem::path(db()).parent_path() / "scan_1.png").string();
  EXPECT_THAT(r.out, HasSubstr("map " + image));
  EXPECT_TRUE(std::filesystem::is_regular_file(image));
  EXPECT_THAT(r.out, HasSubstr("prom_N_per_mm"));
  EXPECT_THAT(r.out, HasSubstr("\n   1 ")) << "one line per peak, numbered: " << r.out;
}

TEST_F(MapCommand, ResolutionAndColormapChangeTheOutput) {
  const CliResult viridis = run_cli({"map", "1", "--db", db(), "--out", file("viridis.png"), "--json"});
  const CliResult magma =
      run_cli({"map", "1", "--db", db(), "--out", file("magma.png"), "--colormap", "magma", "--json"});
  const CliResult coarse =
      run_cli({"map", "1", "--db", db(), "--out", file("coarse.png"), "--resolution-mm", "0.5", "--json"});
  ASSERT_EQ(viridis.code, 0) << viridis.err;
  ASSERT_EQ(magma.code, 0) << magma.err;
  ASSERT_EQ(coarse.code, 0) << coarse.err;
  const cv::Mat a = cv::imread(file("viridis.png"));
  const cv::Mat b = cv::imread(file("magma.png"));
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1), 0.0) << "another colormap draws other colours";
  // The field CSV has one value per 0.5 mm instead of per 0.1 mm: far fewer bytes.
  const auto csv = [](const CliResult& r) {
    return json::parse(r.out).at("data_files")[0].get<std::string>();
  };
  EXPECT_LT(std::filesystem::file_size(csv(coarse)) * 5, std::filesystem::file_size(csv(viridis)));
}

TEST_F(MapCommand, BadArgumentsExitTwoNamingTheFlag) {
  expect_usage_error(run_cli({"map", "1", "--db", db(), "--resolution-mm", "0"}), "--resolution-mm");
  expect_usage_error(run_cli({"map", "1", "--db", db(), "--resolution-mm", "-1"}), "--resolution-mm");
  expect_usage_error(run_cli({"map", "1", "--db", db(), "--resolution-mm", "nan"}), "--resolution-mm");
  expect_usage_error(run_cli({"map", "1", "--db", db(), "--resolution-mm", "1.5"}),
                     "--resolution-mm");  // > 1 mm step
  expect_usage_error(run_cli({"map", "1", "--db", db(), "--colormap", "jet"}), "--colormap");
  expect_usage_error(run_cli({"map", "1", "--db", db(), "--out", file("no_such_folder/map.png")}), "--out");
  expect_usage_error(run_cli({"map", "1", "--db", db(), "--out", file("map.jpg")}), "--out");
  expect_usage_error(run_cli({"map", "99", "--db", db()}), "99");
  expect_usage_error(run_cli({"map", "not-a-uuid", "--db", db()}), "not-a-uuid");
  expect_usage_error(run_cli({"map", "1", "--db", file("missing.db")}), "--db");
  expect_usage_error(run_cli({"map", "--db", db()}), "ID");
  EXPECT_FALSE(std::filesystem::exists(file("missing.db"))) << "a missing database is not created";
  EXPECT_FALSE(std::filesystem::exists(file("map.jpg")));
}

TEST_F(MapCommand, AFileThatIsNotADatabaseExitsFour) {
  const std::string junk = file("junk.db");
  std::ofstream(junk)
      << "this is not an SQLite database, just text that is long enough to have a header page";
  const CliResult r = run_cli({"map", "1", "--db", junk});
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_THAT(r.err, HasSubstr("junk.db"));
}

TEST_F(MapCommand, HelpNamesEveryOption) {
  const CliResult r = run_cli({"map", "--help"});
  EXPECT_EQ(r.code, 0);
  for (const char* flag : {"--db", "--out", "--resolution-mm", "--colormap", "--json"}) {
    EXPECT_THAT(r.out, HasSubstr(flag)) << flag;
  }
}

}  // namespace
}  // namespace palp::cli

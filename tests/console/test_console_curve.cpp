// A point's force-indentation curve and the modulus map through the console's API, on small
// simulated scans: a curve scan (fitted contacts, a modulus), a threshold scan and a
// continuous scan (no curve: their contact is the threshold crossing), and the 400s and 404s.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "console_scans.hpp"
#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/console/server.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "scratch_dir.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using namespace palp::console::testing;
using palp::testing::read_fixture;
using palp::testing::ScratchDir;
using ::testing::HasSubstr;

std::string replaced_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "'" << from << "' is not in the fixture";
    return text;
  }
  return text.replace(at, from.size(), to);
}

// The uniform phantom's curve fixture on a 3 x 2 point corner of its region (1 mm steps).
std::string small_curve_scan() {
  return replaced_once(read_fixture("uniform_phantom.toml"), "size_mm = [80, 25]", "size_mm = [2, 1]");
}

// The one-ball strip (threshold contacts) on 3 x 2 points at 2 mm.
std::string small_threshold_scan() {
  return replaced_once(palp::testing::with_threshold_method(read_fixture("test_one_ball.toml")),
                       "size_mm = [10, 6]", "size_mm = [4, 2]");
}

json json_of(const Reply& r) { return json::parse(r.body); }

// The size a PNG says it has (its IHDR chunk: big-endian width and height at bytes 16 and 20).
std::pair<int, int> png_size(const std::string& png) {
  const auto be32 = [&](std::size_t at) {
    int v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(png[at + i]);
    return v;
  };
  return {be32(16), be32(20)};
}

TEST(ConsoleCurve, ServesASamplesCurveWithItsIndentationFromTheFittedContact) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  const std::int64_t id = run_to_completion(port, small_curve_scan());
  ASSERT_NE(id, 0);
  const std::string base = "/api/scans/" + std::to_string(id);

  const Reply r = get(port, base + "/curve?ix=1&iy=1");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.header("Content-Type"), "application/json");
  const json c = json_of(r);
  EXPECT_EQ(c["scan_id"], id);
  EXPECT_EQ(c["contact"], "fit");
  const json& s = c["sample"];
  EXPECT_EQ(s["ix"], 1);
  EXPECT_EQ(s["iy"], 1);
  EXPECT_EQ(s["contact_method"], "fit");
  for (const char* key : {"x_mm", "y_mm", "contact_z_mm", "contact_sigma_mm", "stiffness_n_per_mm",
                          "modulus_kpa", "baseline_n", "fit_rms_n", "depth_mm"}) {
    EXPECT_TRUE(s[key].is_number()) << key << ": " << s.dump();
  }
  EXPECT_TRUE(s["flags"].is_number_integer());
  EXPECT_TRUE(c["flag_names"].is_array());
  EXPECT_EQ(c["columns"], (json{"time_s", "stage_z_mm", "indentation_mm", "tau_1_g", "tau_2_g", "tau_3_g",
                                "normal_force_n"}));

  // The readings are the stored curve's, each its stage Z less the fitted contact.
  storage::Database db = storage::Database::open(dir.file("console.db"), {storage::OpenOptions::Mode::kRead});
  storage::Repository repo(db);
  std::int64_t sample_id = 0;
  for (const auto& smp : repo.list_samples(id))
    if (smp.ix == 1 && smp.iy == 1) sample_id = smp.id;
  ASSERT_NE(sample_id, 0);
  const auto curve = repo.list_curve(sample_id);
  ASSERT_GT(curve.size(), 10u);
  ASSERT_EQ(c["readings"].size(), curve.size());
  const double contact_z_mm = s["contact_z_mm"];
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const json& reading = c["readings"][i];
    EXPECT_EQ(reading["time_s"], curve[i].time_s);
    EXPECT_EQ(reading["stage_z_mm"], curve[i].stage_z_mm);
    EXPECT_EQ(reading["indentation_mm"], curve[i].stage_z_mm - contact_z_mm);
    EXPECT_EQ(reading["normal_force_n"], curve[i].normal_force_n);
    EXPECT_EQ(reading["tau_2_g"], curve[i].tau_g[1]);
  }
  EXPECT_LT(c["readings"].front()["indentation_mm"].get<double>(), 0.0) << "the stroke starts above contact";
  EXPECT_GT(c["readings"].back()["indentation_mm"].get<double>(), s["depth_mm"].get<double>() * 0.5);

  // A point of the scan: the sample nearest it.
  const double x = s["x_mm"], y = s["y_mm"];
  const json near = json_of(
      get(port, base + "/curve?x_mm=" + std::to_string(x + 0.3) + "&y_mm=" + std::to_string(y - 0.4)));
  EXPECT_EQ(near["sample"]["ix"], 1);
  EXPECT_EQ(near["sample"]["iy"], 1);
  const json corner = json_of(get(port, base + "/curve?x_mm=-100&y_mm=-100"));
  EXPECT_EQ(corner["sample"]["ix"], 0);
  EXPECT_EQ(corner["sample"]["iy"], 0);
}

TEST(ConsoleCurve, ServesTheModulusMapBesideTheStiffnessMap) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  const std::int64_t id = run_to_completion(port, small_curve_scan());
  ASSERT_NE(id, 0);
  const std::string base = "/api/scans/" + std::to_string(id);
  const json details = json_of(get(port, base));
  ASSERT_TRUE(details["modulus"].is_object()) << details.dump();
  const double median_kpa = details["modulus"]["median_kpa"];
  EXPECT_GT(median_kpa, 1.0) << "kPa, not N/mm";

  const Reply stiffness = get(port, base + "/map.png");
  const Reply modulus = get(port, base + "/modulus.png");
  ASSERT_EQ(stiffness.status, 200) << stiffness.body;
  ASSERT_EQ(modulus.status, 200) << modulus.body;
  EXPECT_EQ(modulus.header("Content-Type"), "image/png");
  EXPECT_NE(modulus.body, stiffness.body);
  // Its value range is the moduli's, in kPa; the stiffness map's stays in N/mm.
  std::istringstream range(modulus.header("X-Palpate-Value-Range"));
  double lo = 0.0, hi = 0.0;
  range >> lo >> hi;
  EXPECT_NEAR(0.5 * (lo + hi), median_kpa, 0.5 * median_kpa) << modulus.header("X-Palpate-Value-Range");
  std::istringstream stiffness_range(stiffness.header("X-Palpate-Value-Range"));
  double k_lo = 0.0, k_hi = 0.0;
  stiffness_range >> k_lo >> k_hi;
  EXPECT_LT(k_hi, lo) << "the stiffness map in N/mm, the modulus map in kPa";
  // A colour range of its own, checked as the stiffness map's is.
  EXPECT_EQ(get(port, base + "/modulus.png?min=1&max=1000").status, 200);
  const Reply bad = get(port, base + "/modulus.png?min=5&max=1");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(json_of(bad)["key"], "max");
  // Both images are laid out as the details' map_area says (the page turns clicks with it).
  const json& area = details["map_area"];
  ASSERT_TRUE(area.is_object()) << details.dump();
  EXPECT_EQ(png_size(stiffness.body),
            std::pair(area["image_px"][0].get<int>(), area["image_px"][1].get<int>()));
  EXPECT_EQ(png_size(modulus.body), png_size(stiffness.body));
  EXPECT_NEAR(area["x_mm"][0].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(area["x_mm"][1].get<double>(), 12.0, 1e-9);
  EXPECT_NEAR(area["y_mm"][0].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(area["y_mm"][1].get<double>(), 11.0, 1e-9);
  EXPECT_GT(area["map_px"][2].get<int>(), 0);
}

TEST(ConsoleCurve, AThresholdScanHasNoCurveAndNoModulusMap) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  const std::int64_t id = run_to_completion(port, small_threshold_scan());
  ASSERT_NE(id, 0);
  const std::string base = "/api/scans/" + std::to_string(id);
  const Reply r = get(port, base + "/curve?ix=0&iy=1");
  ASSERT_EQ(r.status, 200) << r.body;
  const json c = json_of(r);
  EXPECT_EQ(c["contact"], "threshold_crossing");
  EXPECT_EQ(c["sample"]["contact_method"], "threshold");
  EXPECT_EQ(c["sample"]["iy"], 1);
  EXPECT_TRUE(c["sample"]["stiffness_n_per_mm"].is_number());
  EXPECT_TRUE(c["sample"]["modulus_kpa"].is_null());
  EXPECT_EQ(c["readings"], json::array());

  EXPECT_TRUE(json_of(get(port, base))["modulus"].is_null());
  const Reply modulus = get(port, base + "/modulus.png");
  EXPECT_EQ(modulus.status, 404);
  EXPECT_THAT(json_of(modulus)["error"].get<std::string>(), HasSubstr("no modulus map"));
  EXPECT_EQ(get(port, base + "/map.png").status, 200);
}

TEST(ConsoleCurve, AContinuousScansGridPointHasNoCurve) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  std::string config =
      replaced_once(small_threshold_scan(), "strategy = \"raster\"", "strategy = \"continuous\"");
  config = replaced_once(config, "size_mm = [4, 2]", "size_mm = [4, 4]");
  const std::int64_t id = run_to_completion(port, config);
  ASSERT_NE(id, 0);
  const Reply r = get(port, "/api/scans/" + std::to_string(id) + "/curve?x_mm=73&y_mm=20.5");
  ASSERT_EQ(r.status, 200) << r.body;
  const json c = json_of(r);
  EXPECT_EQ(c["contact"], "threshold_crossing");
  EXPECT_EQ(c["sample"]["strategy"], "continuous");
  EXPECT_TRUE(c["sample"]["stiffness_n_per_mm"].is_number());
  EXPECT_EQ(c["readings"], json::array());
}

TEST(ConsoleCurve, UnknownScansAndSamplesAre404AndBadPointsAre400NamingTheParameter) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  EXPECT_EQ(get(port, "/api/scans/1/curve?ix=0&iy=0").status, 404);  // no database yet
  EXPECT_EQ(get(port, "/api/scans/1/modulus.png").status, 404);
  const std::int64_t id = run_to_completion(port, small_threshold_scan());
  ASSERT_NE(id, 0);
  const std::string base = "/api/scans/" + std::to_string(id);
  for (const std::string& target : std::vector<std::string>{
           "/api/scans/999/curve?ix=0&iy=0", "/api/scans/abc/curve", "/api/scans/999/modulus.png",
           base + "/curve?ix=7&iy=0", base + "/curve?ix=0&iy=9999999"}) {
    const Reply r = get(port, target);
    EXPECT_EQ(r.status, 404) << target << " " << r.body;
    EXPECT_EQ(r.header("Content-Type"), "application/json") << target;
    EXPECT_TRUE(json_of(r)["error"].is_string()) << target;
  }
  EXPECT_THAT(json_of(get(port, base + "/curve?ix=7&iy=0"))["error"].get<std::string>(),
              HasSubstr("no sample at ix 7, iy 0"));
  const std::string curve = base + "/curve";
  for (const auto& [query, key] :
       std::vector<std::pair<std::string, std::string>>{{"", "x_mm"},
                                                        {"?ix=1", "iy"},
                                                        {"?iy=1", "ix"},
                                                        {"?ix=-1&iy=0", "ix"},
                                                        {"?ix=a&iy=0", "ix"},
                                                        {"?ix=99999999&iy=0", "ix"},
                                                        {"?x_mm=1", "y_mm"},
                                                        {"?x_mm=abc&y_mm=1", "x_mm"},
                                                        {"?x_mm=1&y_mm=nan", "y_mm"},
                                                        {"?ix=0&iy=0&x_mm=1", "ix"}}) {
    const Reply r = get(port, curve + query);
    EXPECT_EQ(r.status, 400) << query << " " << r.body;
    if (r.status == 400) {
      EXPECT_EQ(json_of(r)["key"], key) << query;
    }
  }
  // Read-only: a client that only watches (the one that started the scan holds the control)
  // reads curves and modulus maps; a route that claimed the control would answer it 409.
  EXPECT_EQ(post(port, "/api/control", "", as_client("watcher")).status, 409);
  EXPECT_EQ(get(port, base + "/curve?ix=0&iy=0", as_client("watcher")).status, 200);
  EXPECT_EQ(get(port, base + "/modulus.png", as_client("watcher")).status, 404);  // a threshold scan: none
}

}  // namespace
}  // namespace palp::console

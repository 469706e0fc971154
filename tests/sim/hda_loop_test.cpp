// Hazard detection and avoidance in the loop (data/scenarios/nominal_lsam_hda.yaml,
// sim/hda_model.h): the hazard LIDAR's gimbal scan in the approach, the map on
// the navigation estimate, the divert to the selected site, the touchdown
// there, and the summary's `hda` block scored against the truth terrain.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/output.h"
#include "env/dem.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

TEST(HdaLoop, DivertsFromTheBoulderFieldToATrulySafeSite) {
  const fs::path dir = testing::MakeTempDir("hda_loop");
  const testing::CliResult r = testing::RunCli(
      "run " + (testing::SourceDir() / "data/scenarios/nominal_lsam_hda.yaml").string() +
      " --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "summary.json"));
  ASSERT_EQ(s["outcome"], "landed") << s.dump(2);
  const nlohmann::json& h = s["hda"];
  ASSERT_EQ(h["status"], "ok") << h.dump(2);
  EXPECT_EQ(h["frames_used"].get<int>(), 9);
  EXPECT_TRUE(h["site_truly_safe"].get<bool>());
  EXPECT_LE(h["false_negative_rate"].get<double>(), 0.01);
  EXPECT_GE(h["false_positive_rate"].get<double>(), 0.0);
  const double e = h["selected_site_L_m"][0], n = h["selected_site_L_m"][1];
  EXPECT_NEAR(h["divert_m"].get<double>(), std::hypot(e, n), 1e-9);
  EXPECT_GT(h["divert_m"].get<double>(), 6.0);  // the target itself is no site
  EXPECT_LE(h["divert_m"].get<double>(), 150.0);
  EXPECT_LT(s["touchdown"]["distance_to_selected_site_m"].get<double>(), 1.0);
  ASSERT_TRUE(s.contains("diverts"));
  EXPECT_TRUE(s["diverts"][0]["accepted"].get<bool>());
  // The map: the target's cell is a hazard; the files are there.
  for (const char* f :
       {"result.json", "hazard.tif", "slope.tif", "roughness.tif", "cost.tif", "hazard.png"}) {
    EXPECT_TRUE(fs::exists(dir / "hda" / f)) << f;
  }
  const nlohmann::json res = nlohmann::json::parse(ReadTextFile(dir / "hda" / "result.json"));
  EXPECT_TRUE(res["truth"]["site_truly_safe"].get<bool>());
  const std::unique_ptr<RasterTerrain> hz = LoadDem(dir / "hda" / "hazard.tif");
  const double lat = 0.0, lon = 23.5 * kDegToRad;
  EXPECT_EQ(hz->CalcHeight(lat, lon), 1.0);
}

}  // namespace
}  // namespace trnsim

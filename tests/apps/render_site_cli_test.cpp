// trnsim render on the README's example site (data/terrain/procedural_site.yaml,
// 2 km at 1 m posts) with the shipped camera, and along a scenario with a
// chosen sun. Slow (full-size meshes, a flown scenario): labelled e2e.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <string>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

const fs::path& SiteDem() {
  static const fs::path dem = [] {
    const fs::path dir = testing::MakeProgramTempDir("render_site_dem");
    const testing::CliResult r =
        testing::RunCli("terrain generate " +
                        (testing::SourceDir() / "data/terrain/procedural_site.yaml").string() +
                        " --out " + (dir / "site.tif").string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return dir / "site.tif";
  }();
  return dem;
}

std::string Camera(const std::string& file = "data/sensors/nav_camera.yaml") {
  return (testing::SourceDir() / file).string();
}

TEST(RenderSiteCli, ShippedCameraRendersTheExampleSiteFrom30mTo15km) {
  // The mesh is clipped to the 2 km DEM, whatever the camera's mesh half-width.
  const fs::path dir = testing::MakeTempDir("render_site_altitudes");
  // Poses "x y z": the site from 30 m, the README's example (above the fresh
  // crater 300 m east) and the site from 1.5 and 15 km.
  for (const char* pose : {"0 0 30", "250 0 300", "0 0 1500", "0 0 15000"}) {
    const std::string altitude = std::string(pose).substr(std::string(pose).rfind(' ') + 1);
    const fs::path out = dir / altitude;
    const testing::CliResult r = testing::RunCli(
        "render --dem " + SiteDem().string() + " --pose \"" + pose + " 0 0 0\" --camera " +
        Camera() + " --sun-az 270 --sun-el 12 --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << "altitude " << altitude << " m: " << r.output;
    const auto j = nlohmann::json::parse(ReadTextFile(out / "frame.json"));
    EXPECT_TRUE(j["valid"].get<bool>()) << altitude;
  }
}

TEST(RenderSiteCli, MeshHalfWidthAsLargeAsTheDemIsClippedNotAnError) {
  const fs::path dir = testing::MakeTempDir("render_site_clip");
  std::string cam = ReadTextFile(Camera());
  const std::string from = "half_width_m: 5000";
  ASSERT_NE(cam.find(from), std::string::npos);
  cam.replace(cam.find(from), from.size(), "half_width_m: 1000");
  WriteFileAtomically(dir / "cam.yaml", cam);
  const testing::CliResult r =
      testing::RunCli("render --dem " + SiteDem().string() + " --pose \"0 0 300 0 0 0\" --camera " +
                      (dir / "cam.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(RenderSiteCli, ScenarioFramesUseTheGivenSun) {
  const fs::path dir = testing::MakeTempDir("render_scenario_sun");
  std::string cam = ReadTextFile(Camera());
  const std::string from = "half_width_m: 5000";
  cam.replace(cam.find(from), from.size(), "half_width_m: 2000");
  WriteFileAtomically(dir / "cam.yaml", cam);
  const testing::CliResult r = testing::RunCli(
      "render --scenario " + (testing::SourceDir() / "data/scenarios/nominal_lsam.yaml").string() +
      " --times 4805 --camera " + (dir / "cam.yaml").string() + " --sun-az 270 --sun-el 8 --out " +
      (dir / "frames").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  int sidecars = 0;
  for (const auto& e : fs::directory_iterator(dir / "frames")) {
    if (e.path().extension() != ".json") continue;
    ++sidecars;
    const auto j = nlohmann::json::parse(ReadTextFile(e.path()));
    EXPECT_NEAR(j["sun"]["azimuth_deg_L"].get<double>(), -90.0, 1e-6) << e.path();
    EXPECT_NEAR(j["sun"]["elevation_deg_L"].get<double>(), 8.0, 1e-6) << e.path();
    // The scenario's world has procedural detail: the frame is cast on rings
    // under its footprint, through the ray-cast camera.
    EXPECT_EQ(j["renderer_backend"], "raycast") << e.path();
    EXPECT_NE(j["renderer_reason"].get<std::string>().find("procedural detail"), std::string::npos)
        << e.path();
  }
  EXPECT_EQ(sidecars, 1);
  EXPECT_NE(r.output.find("terrain detail cache:"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace trnsim

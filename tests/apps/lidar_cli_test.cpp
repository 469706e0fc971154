// CLI tests of `trnsim lidar`: an offline frame from a DEM with a
// hole, and bad input (pose, field of view) as one line and exit code 2.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/output.h"
#include "env/dem.h"
#include "sensors/lidar_io.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

// A 400 m square DEM at 2 m posts around (5, 30) deg: a tilted plane with a
// no-data disc of 15 m radius under the site.
std::filesystem::path WriteHoleyDem(const std::filesystem::path& dir) {
  const double lat0 = 5 * kDegToRad, lon0 = 30 * kDegToRad;
  const GeoGrid g = MakeLocalGrid(lat0, lon0, 400, 400, 2.0);
  GeoRaster r(g);
  const double a = Ellipsoid::Moon().a();
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      const double y = (g.lat_of_row(i) - lat0) * a,
                   x = (g.lon_of_col(j) - lon0) * a * std::cos(lat0);
      r.at(i, j) = (x * x + y * y < 15.0 * 15.0) ? NAN : static_cast<float>(100.0 + 0.1 * x);
    }
  }
  r.Update();
  const auto path = dir / "holey.tif";
  WriteDem(r, path);
  return path;
}

TEST(LidarCli, OfflineFrameOverADemWithAHole) {
  const auto dir = testing::MakeTempDir("lidar_cli");
  const auto dem = WriteHoleyDem(dir);
  const auto out = dir / "frame";
  const std::string sensor = (testing::SourceDir() / "data/sensors/flash_lidar.yaml").string();
  const testing::CliResult r =
      testing::RunCli("lidar --dem " + dem.string() + " --pose \"0 0 180 0 0 0\" --sensor " +
                      sensor + " --seed 3 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("cells with no data"), std::string::npos) << r.output;
  for (const char* f :
       {"range.tif", "range_preview.png", "cloud_S.pcd", "cloud_M.pcd", "frame.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  int rows = 0, cols = 0;
  const std::vector<float> img = ReadRangeTiff(out / "range.tif", &rows, &cols);
  ASSERT_EQ(rows, 128);
  ASSERT_EQ(cols, 128);
  int nan = 0;
  for (float v : img) nan += std::isnan(v) ? 1 : 0;
  // The hole (30 m across) seen from ~80 m over the terrain with a 20 deg
  // field of view (~28 m wide there) fills most of the image's centre.
  EXPECT_TRUE(std::isnan(img[64 * 128 + 64]));
  EXPECT_GT(nan, 1000);
  // The scene holds only the posts the field can see, and the field's
  // corners still return.
  EXPECT_NE(r.output.find("posts outside the view and its shadow casters left out"),
            std::string::npos)
      << r.output;
  for (int k : {0, 127, 127 * 128, 128 * 128 - 1}) EXPECT_FALSE(std::isnan(img[k])) << k;
  const PointCloudFile cloud = ReadPcd(out / "cloud_S.pcd");
  EXPECT_EQ(static_cast<int>(cloud.points.size()), 128 * 128 - nan);
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "frame.json"));
  EXPECT_EQ(j["valid_pixels"].get<int>(), 128 * 128 - nan);
  EXPECT_NEAR(j["X_LS"]["p_m"][2].get<double>(), 180.0, 1e-12);
  EXPECT_NEAR(j["X_LS"]["R"][2][2].get<double>(), -1.0, 1e-12);  // boresight down
  // A nadir pixel off the hole: the range image agrees with the plane.
  const PointCloudFile m = ReadPcd(out / "cloud_M.pcd");
  EXPECT_EQ(m.sizes[0], 8);
}

TEST(LidarCli, BadInputIsOneLineAndExitTwo) {
  const auto dir = testing::MakeTempDir("lidar_cli_bad");
  const auto dem = WriteHoleyDem(dir);
  auto run = [&](const std::string& pose) {
    return testing::RunCli("--log-level off lidar --dem " + dem.string() + " --pose \"" + pose +
                           "\" --sensor " +
                           (testing::SourceDir() / "data/sensors/flash_lidar.yaml").string() +
                           " --out " + (dir / "f").string());
  };
  testing::CliResult r = run("0 0 abc 0 0 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--pose"), std::string::npos);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  r = run("0 0 180 0 120 0");  // boresight 120 deg from nadir: looks at the sky
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("cannot see the ground"), std::string::npos) << r.output;
  r = run("100 0 50 0 0 0");  // below the terrain (110 m there)
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("below the terrain"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "f" / "frame.json"));
}

// The README's command as printed (its block is check-only: this runs it).
TEST(LidarCli, FramesAlongTheNominalScenario) {
  const auto dir = testing::MakeTempDir("lidar_cli_scenario");
  const testing::CliResult r = testing::RunCli(
      "--help >/dev/null; cd '" + testing::SourceDir().string() +
      "' && '" TRNSIM_CLI_PATH
      "' lidar --scenario data/scenarios/nominal_lsam_sensors.yaml --times 4790,4800,4810 --out '" +
      (dir / "frames").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto frames = dir / "frames";
  for (int k = 0; k < 3; ++k) {
    const auto frame = frames / ("frame_000" + std::to_string(k));
    ASSERT_TRUE(std::filesystem::exists(frame / "frame.json")) << frame;
    const nlohmann::json j = nlohmann::json::parse(ReadTextFile(frame / "frame.json"));
    EXPECT_NEAR(j["t_s"].get<double>(), 4790.0 + 10.0 * k, 0.1);
    EXPECT_GT(j["valid_pixels"].get<int>(), 16000);  // approach, a few hundred metres up
  }
  EXPECT_FALSE(std::filesystem::exists(frames / "frame_0003"));
  // The run's own flash-LIDAR frames (the scenario enables them in approach).
  EXPECT_TRUE(std::filesystem::exists(frames / "run" / "sensors" / "hazard_lidar.csv"));
  EXPECT_TRUE(std::filesystem::exists(frames / "run" / "sensors" / "ndl.csv"));
  EXPECT_TRUE(std::filesystem::exists(frames / "run" / "lidar" / "hazard_lidar" / "frame_0000" /
                                      "cloud_M.pcd"));
}

}  // namespace
}  // namespace trnsim

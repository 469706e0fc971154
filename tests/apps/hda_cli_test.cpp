// CLI tests of `trnsim hda`: frames cast by `trnsim lidar` over a DEM with a
// rock, scored against that DEM; an all-hazard DEM gives `failed` (exit 0,
// maps written); bad input is one line and exit code 2.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/output.h"
#include "env/dem.h"
#include "sensors/lidar_io.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

constexpr double kLat = 5.0 * kDegToRad, kLon = 30.0 * kDegToRad;

// A 40 m square DEM at 0.05 m posts around (5, 30) deg: 100 m + slope * East,
// with a hemispherical rock of radius 0.6 m at (1.5, 1.0) m East/North.
fs::path WriteTestDem(const fs::path& dir, double slope, const std::string& name) {
  const GeoGrid g = MakeLocalGrid(kLat, kLon, 40, 40, 0.05);
  GeoRaster r(g);
  const LandingFrame L(kLat, kLon);
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      const Eigen::Vector3d p =
          L.ToL(Ellipsoid::Moon().CalcCartesian({g.lat_of_row(i), g.lon_of_col(j), 0.0}));
      const double d2 = (p.x() - 1.5) * (p.x() - 1.5) + (p.y() - 1.0) * (p.y() - 1.0);
      r.at(i, j) =
          static_cast<float>(100.0 + slope * p.x() + (d2 < 0.36 ? std::sqrt(0.36 - d2) : 0));
    }
  }
  r.Update();
  const fs::path path = dir / name;
  trnsim::WriteDem(r, path);
  return path;
}

std::string Lidar(const fs::path& dem, const fs::path& out, double e, double n, double z) {
  const testing::CliResult r = testing::RunCli(
      "--log-level off lidar --dem " + dem.string() + " --pose \"" + std::to_string(e) + " " +
      std::to_string(n) + " " + std::to_string(z) + " 0 0 0\" --sensor " +
      (testing::SourceDir() / "data/sensors/flash_lidar.yaml").string() + " --seed 5 --out " +
      out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out.string();
}

TEST(HdaCli, MosaicOfFramesSelectsATrulySafeSite) {
  const fs::path dir = testing::MakeTempDir("hda_cli");
  const fs::path dem = WriteTestDem(dir, 0.02, "rock.tif");
  std::string frames;
  int k = 0;
  for (double e : {-3.0, 3.0}) {
    for (double n : {-3.0, 3.0}) {
      frames +=
          (frames.empty() ? "" : ",") + Lidar(dem, dir / ("f" + std::to_string(k++)), e, n, 130.0);
    }
  }
  const fs::path out = dir / "out";
  const testing::CliResult r =
      testing::RunCli("hda --frames " + frames + " --vehicle robotic --truth-dem " + dem.string() +
                      " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f :
       {"result.json", "hazard.tif", "slope.tif", "roughness.tif", "cost.tif", "hazard.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "result.json"));
  ASSERT_EQ(j["status"], "ok") << j.dump(2);
  EXPECT_NEAR(j["grid_resolution_m"].get<double>(), 0.1, 1e-12);
  const double e = j["site"]["e_m"], n = j["site"]["n_m"];
  EXPECT_GT(std::hypot(e - 1.5, n - 1.0), 2.0 + 0.5) << "the site touches the rock";
  EXPECT_NEAR(j["site"]["slope_deg"].get<double>(), std::atan(0.02) / kDegToRad, 0.3);
  // Latitude/longitude agree with East/North in the landing frame.
  const LandingFrame L(kLat, kLon);
  const Geodetic g = L.GeodeticOfL(Eigen::Vector3d(e, n, j["site"]["height_m"].get<double>()));
  EXPECT_NEAR(j["site"]["lat_deg"].get<double>(), g.lat_rad / kDegToRad, 1e-9);
  EXPECT_NEAR(j["site"]["lon_deg"].get<double>(), g.lon_rad / kDegToRad, 1e-9);
  ASSERT_TRUE(j.contains("truth"));
  EXPECT_TRUE(j["truth"]["site_truly_safe"].get<bool>());
  EXPECT_GT(j["truth"]["true_positive"].get<int>(), 10);  // the rock
  EXPECT_LE(j["truth"]["false_negative_rate"].get<double>(), 0.05);
  // The hazard GeoTIFF: 0, 1 or no data, on the ellipsoid's geographic grid.
  const std::unique_ptr<RasterTerrain> hz = LoadDem(out / "hazard.tif");
  int ones = 0;
  for (float v : hz->raster().data()) {
    ASSERT_TRUE(std::isnan(v) || v == 0.0f || v == 1.0f) << v;
    ones += v == 1.0f ? 1 : 0;
  }
  EXPECT_GT(ones, 10);
  EXPECT_NEAR(hz->resolution_m(), 0.1, 0.01);
  const double rock_hazard =
      hz->CalcHeight(L.GeodeticOfL({1.5, 1.0, 0}).lat_rad, L.GeodeticOfL({1.5, 1.0, 0}).lon_rad);
  EXPECT_EQ(rock_hazard, 1.0);
}

TEST(HdaCli, AllHazardFieldFailsWithExitZeroAndMaps) {
  const fs::path dir = testing::MakeTempDir("hda_cli_failed");
  const fs::path dem = WriteTestDem(dir, 0.35, "steep.tif");  // 19 deg everywhere
  const std::string f = Lidar(dem, dir / "f0", 0.0, 0.0, 130.0);
  const fs::path out = dir / "out";
  const testing::CliResult r =
      testing::RunCli("hda --frames " + f + " --vehicle robotic --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "result.json"));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_FALSE(j["reason"].get<std::string>().empty());
  EXPECT_FALSE(j.contains("site"));
  EXPECT_GT(j["hazard_fraction"].get<double>(), 0.99);
  for (const char* file : {"hazard.tif", "slope.tif", "roughness.tif", "cost.tif", "hazard.png"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
}

TEST(HdaCli, BadInputIsOneLineAndExitTwo) {
  const fs::path dir = testing::MakeTempDir("hda_cli_bad");
  const testing::CliResult help = testing::RunCli("hda --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--frames"), std::string::npos) << help.output;
  auto expect_bad = [](const std::string& args, const std::string& says) {
    const testing::CliResult r = testing::RunCli("--log-level off hda " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  };
  const std::string out = " --out " + (dir / "out").string();
  expect_bad("--frames " + (dir / "nowhere").string() + " --vehicle lsam" + out,
             "no such frame folder");
  // A frame folder whose cloud has no points.
  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  WritePcd(empty / "cloud_M.pcd", {}, {}, true);
  WriteFileAtomically(empty / "frame.json",
                      R"({"X_MS": {"R": [[1,0,0],[0,1,0],[0,0,1]], "p_m": [1738540, 0, 100]}})");
  expect_bad("--frames " + empty.string() + " --vehicle lsam" + out, "no points");
  expect_bad("--frames " + empty.string() + " --vehicle rover" + out, "unknown vehicle");
}

}  // namespace
}  // namespace trnsim

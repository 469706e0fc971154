// A world (a terrain stack with procedural detail, data/terrain/world_nominal.yaml)
// through the CLI: any region at any spacing, the features of a region, and
// frames from 1 km and 10 km that agree where they overlap.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "core/output.h"
#include "env/dem.h"
#include "render/image_io.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

std::string World() { return (testing::SourceDir() / "data/terrain/world_nominal.yaml").string(); }

TEST(WorldCli, GeneratesAnyRegionAtAnySpacingFromTheSameWorld) {
  const fs::path dir = testing::MakeTempDir("world_generate");
  const fs::path fine = dir / "fine.tif", coarse = dir / "coarse.tif";
  auto r = RunCli("terrain generate " + World() +
                  " --center 0,23.5 --size-m 64,64 --spacing-m 0.25 --out " + fine.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCli("terrain generate " + World() +
             " --center 0,23.5 --size-m 64,64 --spacing-m 2 --out " + coarse.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto f = LoadDem(fine.string()), c = LoadDem(coarse.string());
  EXPECT_NEAR(f->resolution_m(), 0.25, 0.01);
  EXPECT_NEAR(c->resolution_m(), 2.0, 0.05);
  // Both are the same ground: at the site the fine one, averaged over the
  // coarse post's footprint, is the coarse one within a fraction of the
  // fine relief there.
  const double lat = 0.0, lon = 23.5 * kPi / 180.0;
  const double m_per_rad = 1738.5e3;
  double sum = 0, lo = 1e9, hi = -1e9;
  for (int i = -4; i < 4; ++i) {
    for (int j = -4; j < 4; ++j) {
      const double h =
          f->CalcHeight(lat + (i + 0.5) * 0.25 / m_per_rad, lon + (j + 0.5) * 0.25 / m_per_rad);
      sum += h;
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  }
  EXPECT_NEAR(c->CalcHeight(lat, lon), sum / 64.0, std::max(0.05, 0.5 * (hi - lo)));

  // A procedural config's own region does not take the world's options.
  r = RunCli("terrain generate " +
             (testing::SourceDir() / "data/terrain/procedural_site.yaml").string() +
             " --spacing-m 1 --out " + (dir / "x.tif").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--spacing-m"), std::string::npos) << r.output;
  // A world needs the region and the spacing; a bad one is named.
  r = RunCli("terrain generate " + World() + " --center 0,23.5 --size-m 0,64 --spacing-m 1 --out " +
             (dir / "y.tif").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--size-m"), std::string::npos) << r.output;
  r = RunCli("terrain generate " + World() + " --center 0,23.5 --size-m 64,64 --out " +
             (dir / "y.tif").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--spacing-m"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "y.tif"));
}

TEST(WorldCli, FeaturesListsTheCratersAndRocksOfARegion) {
  const fs::path dir = testing::MakeTempDir("world_features");
  const fs::path csv = dir / "features.csv";
  const auto r = RunCli("terrain features " + World() +
                        " --center 0,23.5 --size-m 400,400 --d-min-m 2 --out " + csv.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const size_t b = r.output.rfind('{');
  const nlohmann::json j = nlohmann::json::parse(r.output.substr(b));
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "kind,layer,lat_deg,lon_deg,x_m,y_m,diameter_m,depth_m,rim_height_m,height_m,tau");
  int craters = 0;
  double max_d = 0;
  while (std::getline(in, line)) {
    if (line.rfind("crater,", 0) == 0) {
      ++craters;
      std::stringstream ss(line);
      std::string cell;
      for (int k = 0; k < 7; ++k) std::getline(ss, cell, ',');
      max_d = std::max(max_d, std::stod(cell));
    }
  }
  EXPECT_EQ(craters, j["craters"].get<int>());
  // Trask, N(>2 m) = 10^-1.1 / 4 per m^2 over 400 m x 400 m: about 3200.
  EXPECT_NEAR(craters, 0.0794 * (1.0 / 4.0 - 1.0 / (120.0 * 120.0)) * 400.0 * 400.0, 300.0);
  EXPECT_LE(max_d, 120.0);
}

TEST(WorldCli, FramesFromOneAndTenKilometresAgreeWhereTheyOverlap) {
  const fs::path dir = testing::MakeTempDir("world_frames");
  // The navigation camera without noise (512 px, 30 deg).
  std::ifstream cam_in(testing::SourceDir() / "data/sensors/nav_camera.yaml");
  std::stringstream cam;
  cam << cam_in.rdbuf();
  std::string text = cam.str();
  const size_t at = text.find("\nnoise: true");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "\nnoise: false");
  std::ofstream(dir / "camera.yaml") << text;
  Image<uint16_t> img[2];
  const int heights[2] = {1000, 10000};
  for (int k = 0; k < 2; ++k) {
    const fs::path out = dir / ("h" + std::to_string(heights[k]));
    const auto r =
        RunCli("render --terrain " + World() + " --camera " + (dir / "camera.yaml").string() +
               " --pose \"0 0 " + std::to_string(heights[k]) + " 0 0 0\" --sun-el 15 --out " +
               out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    img[k] = ReadGrayImage(out / "image.tif");
  }
  // The 1 km frame box-averaged 10 x 10 against the middle of the 10 km frame
  // (GSD ratio 10, both looking down at the site).
  const int w = img[0].width, m = w / 10, c = img[1].width / 2;
  std::vector<double> a, b;
  for (int R = 0; R < m; ++R) {
    for (int C = 0; C < m; ++C) {
      double s = 0;
      for (int r = 0; r < 10; ++r) {
        for (int q = 0; q < 10; ++q)
          s += img[0].pixels[static_cast<size_t>(R * 10 + r) * w + C * 10 + q];
      }
      a.push_back(s / 100.0);
      b.push_back(img[1].pixels[static_cast<size_t>(c - m / 2 + R) * img[1].width + c - m / 2 + C]);
    }
  }
  const double ncc = testing::CalcCorrelation(a, b);
  RecordProperty("ncc", std::to_string(ncc));
  EXPECT_GE(ncc, 0.9);
}

TEST(WorldCli, TheHazardLidarSeesTheWorldsDetailUnderItsFootprint) {
  const fs::path dir = testing::MakeTempDir("world_lidar");
  auto r = RunCli("terrain query " + World() + " --lat 0 --lon 23.5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const double h_site =
      nlohmann::json::parse(r.output.substr(r.output.find('{'))).at("height_m").get<double>();
  r = RunCli("lidar --terrain " + World() + " --pose \"0 0 300 0 0 0\" --sensor " +
             (testing::SourceDir() / "data/sensors/hazard_lidar.yaml").string() + " --out " +
             (dir / "frame").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir / "frame" / "frame.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const double lo = j.at("preview").at("min_range_m"), hi = j.at("preview").at("max_range_m");
  // The nadir range (300 m above the ellipsoid less the ground's height)
  // lies within the frame's ranges, which span the detail's relief under an
  // 11.5 m footprint (rocks and craters of a few metres: decimetres at least).
  EXPECT_LE(lo, 300.0 - h_site + 0.1);
  EXPECT_GE(hi, 300.0 - h_site - 0.1);
  EXPECT_GT(hi - lo, 0.2);
  EXPECT_LT(j.at("no_return_pixels").get<int>(), 512 * 512 / 100);
  // --dem and --terrain together are refused.
  r = RunCli("lidar --terrain " + World() + " --dem " + World() +
             " --pose \"0 0 300 0 0 0\" --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(WorldCli, SlopeAndRoughnessTruthAtAnyFootprint) {
  const fs::path dir = testing::MakeTempDir("world_truth");
  // The world at the site: a 12 m footprint (LSAM) and a 3 m one.
  auto r = RunCli("terrain truth " + World() +
                  " --center 0,23.5 --size-m 60,60 --spacing-m 0.1 --footprint-m 12 --out " +
                  (dir / "lsam").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCli("terrain truth " + World() +
             " --center 0,23.5 --size-m 60,60 --spacing-m 0.1 --footprint-m 3 --out " +
             (dir / "small").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"hazard.tif", "slope.tif", "roughness.tif", "cost.tif", "hazard.png"}) {
    EXPECT_TRUE(fs::exists(dir / "lsam" / f)) << f;
  }
  const nlohmann::json big = nlohmann::json::parse(ReadTextFile(dir / "lsam" / "result.json"));
  const nlohmann::json small = nlohmann::json::parse(ReadTextFile(dir / "small" / "result.json"));
  ASSERT_EQ(big["status"], "ok") << big.dump();
  // The truly safest site passes the limits, and the rough ground makes a
  // part of the map hazardous; a larger footprint finds more of it.
  EXPECT_LE(big["site"]["slope_deg"].get<double>(), 10.0);
  EXPECT_LE(big["site"]["roughness_m"].get<double>(), 0.3);
  const double hb = big["hazard_fraction"].get<double>(),
               hs = small["hazard_fraction"].get<double>();
  EXPECT_GT(hb, 0.01);
  EXPECT_LT(hb, 0.99);
  EXPECT_GT(hb, hs);
  // The bare ellipsoid at 89.5 S: no slope, no roughness, no hazard but the
  // map's border band (cells whose neighbourhood leaves the map: 6 %).
  const fs::path flat = dir / "flat.yaml";
  std::ofstream(flat) << "terrain:\n  site: {lat_deg: -89.5, lon_deg: 45}\n  base: ellipsoid\n";
  r = RunCli("terrain truth " + flat.string() +
             " --center -89.5,45 --size-m 30,30 --spacing-m 0.2 --footprint-m 12 --out " +
             (dir / "flat").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json f = nlohmann::json::parse(ReadTextFile(dir / "flat" / "result.json"));
  EXPECT_LT(f["hazard_fraction"].get<double>(), 0.07);
  EXPECT_LT(f["site"]["slope_deg"].get<double>(), 0.01);
  EXPECT_LT(f["site"]["roughness_m"].get<double>(), 1e-3);
  // Bad input: one line, exit 2.
  r = RunCli("terrain truth " + World() + " --center 0,23.5 --size-m 60,60 --spacing-m 5 --out " +
             (dir / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--spacing-m"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace trnsim

// trnsim terrain generate / query: outputs against the library, and errors.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>

#include "env/dem.h"
#include "env/procedural.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::RunCli;

constexpr const char* kSmall = R"(site_lat_deg: -3.0
site_lon_deg: 20.0
size_m: [300, 200]
resolution_m: 1.0
seed: 8
craters: {d_max_m: 60}
)";

std::filesystem::path WriteSmall(const std::filesystem::path& dir) {
  const auto p = dir / "small.yaml";
  std::ofstream(p) << kSmall;
  return p;
}

TEST(TerrainCli, GenerateWritesAGeoTiffThatQueryReads) {
  const auto dir = testing::MakeTempDir("generate");
  const auto cfg = WriteSmall(dir);
  const auto tif = dir / "out" / "small.tif";
  auto r = RunCli("terrain generate " + cfg.string() + " --out " + tif.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("100 %"), std::string::npos) << r.output;  // progress log
  ASSERT_TRUE(std::filesystem::exists(tif));
  EXPECT_FALSE(std::filesystem::exists(tif.string() + ".partial"));
  // The file holds exactly the in-memory generation.
  const ProceduralTerrain mem = GenerateProceduralTerrain(LoadProceduralTerrainConfigFile(cfg));
  DemConfig dc;
  dc.path = tif;
  const DemProduct file = ReadDem(dc);
  ASSERT_EQ(file.raster.data().size(), mem.raster.data().size());
  EXPECT_EQ(file.raster.data(), mem.raster.data());

  r = RunCli("--log-level warn terrain query " + tif.string() + " --lat -3.0005 --lon 20.0004");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  const auto src = LoadDem(tif);
  const double lat = -3.0005 * kDegToRad, lon = 20.0004 * kDegToRad;
  EXPECT_EQ(j.at("height_m").get<double>(), src->CalcHeight(lat, lon));
  const double slope = std::acos(src->CalcNormalEnu(lat, lon).z()) * kRadToDeg;
  EXPECT_NEAR(j.at("slope_deg").get<double>(), slope, 1e-9);
  EXPECT_EQ(j.at("reference").get<std::string>(), "ellipsoid");
  EXPECT_LT(r.output.find("height_m"), r.output.find("slope_deg"));  // documented key order
  // Bicubic differs from bilinear between posts.
  const auto rc = RunCli("--log-level warn terrain query " + tif.string() +
                         " --lat -3.0005 --lon 20.0004 --interp bicubic");
  ASSERT_EQ(rc.exit_code, 0) << rc.output;
  EXPECT_NE(nlohmann::json::parse(rc.output).at("height_m").get<double>(),
            j.at("height_m").get<double>());
  // A procedural config can be queried directly (generated in memory).
  const auto ry =
      RunCli("--log-level warn terrain query " + cfg.string() + " --lat -3.0005 --lon 20.0004");
  ASSERT_EQ(ry.exit_code, 0) << ry.output;
  EXPECT_NEAR(nlohmann::json::parse(ry.output).at("height_m").get<double>(),
              j.at("height_m").get<double>(), 1e-6);
}

TEST(TerrainCli, QueryLdem4MatchesTheLoader) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.IMG");
  const auto lbl = testing::SharedDataDir() / "moon" / "LDEM_4.LBL";
  const auto r = RunCli("--log-level warn terrain query " + lbl.string() + " --lat 26.1 --lon 3.6");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("height_m").get<double>(),
            LoadDem(lbl)->CalcHeight(26.1 * kDegToRad, 3.6 * kDegToRad));
  EXPECT_LT(std::abs(j.at("height_m").get<double>()), 12000.0);
  const auto p = RunCli("--log-level warn terrain query " + lbl.string() + " --lat 90 --lon 0");
  ASSERT_EQ(p.exit_code, 0) << p.output;
  EXPECT_TRUE(std::isfinite(nlohmann::json::parse(p.output).at("height_m").get<double>()));
}

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(TerrainCli, BadInputGivesOneLineAndExitCode2) {
  const auto dir = testing::MakeTempDir("errors");
  const auto cfg = WriteSmall(dir);
  std::ofstream(dir / "typo.yaml") << "size_m: [100, 100]\ncraters:\n  d_mx_m: 3\n";
  auto r = RunCli("terrain generate " + (dir / "typo.yaml").string() + " --out " +
                  (dir / "x.tif").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("typo.yaml:3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("craters.d_mx_m"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.tif"));

  r = RunCli("terrain generate " + (dir / "missing.yaml").string() + " --out " +
             (dir / "x.tif").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing.yaml"), std::string::npos) << r.output;

  r = RunCli("terrain query " + (dir / "missing.tif").string() + " --lat 0 --lon 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("missing.tif"), std::string::npos) << r.output;

  r = RunCli("--log-level warn terrain query " + cfg.string() + " --lat 10 --lon 20");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("outside the DEM"), std::string::npos) << r.output;

  r = RunCli("terrain query " + cfg.string() + " --lat 95 --lon 20");
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("terrain query " + cfg.string() + " --lat 0 --lon 20 --interp nearest");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("interp"), std::string::npos) << r.output;
  r = RunCli("terrain generate " + cfg.string());  // no --out
  EXPECT_EQ(r.exit_code, 2);

  EXPECT_EQ(RunCli("terrain generate --help").exit_code, 0);
  EXPECT_EQ(RunCli("terrain query --help").exit_code, 0);
}

TEST(TerrainCli, ShippedSiteConfigGenerates) {
  const auto dir = testing::MakeTempDir("shipped");
  const auto tif = dir / "site.tif";
  const auto r = RunCli("--log-level warn terrain generate " +
                        (testing::SourceDir() / "data/terrain/procedural_site.yaml").string() +
                        " --out " + tif.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  DemConfig dc;
  dc.path = tif;
  const DemProduct p = ReadDem(dc);
  EXPECT_EQ(p.raster.cols(), 2000);
  EXPECT_EQ(p.raster.rows(), 2000);
  EXPECT_EQ(p.no_data_count, 0);
  EXPECT_EQ(p.reference.kind, ReferenceSurface::Kind::kNone);
  // An equatorial site: the grid is centred on (0, 0).
  const auto b = p.raster.bounds();
  EXPECT_NEAR(b.lat_min_rad + b.lat_max_rad, 0.0, 1e-12);
  EXPECT_NEAR(b.lon_min_rad + b.lon_max_rad, 0.0, 1e-12);
}

}  // namespace
}  // namespace trnsim

#include "render/terrain_map.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/output.h"
#include "tests/render/terrain_doubles.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {
using testing::ConstantTerrain;
using testing::CraterTerrain;

TEST(TerrainMap, WritesNorthMajorEastMinorGrid) {
  const CraterTerrain crater(500.0, 100.0);
  const LandingFrame L(0.0, 0.0);
  const auto dir = testing::MakeTempDir("terrain_map");
  const auto path = dir / "terrain_map.csv";
  WriteTerrainMap(crater, L, 400.0, 3, path);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
  std::istringstream in(ReadTextFile(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "east_m,north_m,height_m");
  std::vector<std::array<double, 3>> rows;
  while (std::getline(in, line)) {
    std::array<double, 3> r{};
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &r[0], &r[1], &r[2]), 3) << line;
    rows.push_back(r);
  }
  ASSERT_EQ(rows.size(), 9u);
  EXPECT_DOUBLE_EQ(rows[0][0], -400.0);
  EXPECT_DOUBLE_EQ(rows[0][1], -400.0);
  EXPECT_DOUBLE_EQ(rows[1][0], 0.0);  // east varies fastest
  EXPECT_DOUBLE_EQ(rows[1][1], -400.0);
  EXPECT_DOUBLE_EQ(rows[3][1], 0.0);
  EXPECT_NEAR(rows[4][2], -100.0, 1e-6);  // the centre is the crater's floor
  EXPECT_EQ(rows[0][2], 0.0);             // corners (566 m out) are outside the bowl
  // (east, north) = (400, 0): h = -100 (1 - 0.64) = -36, to the tangent-plane approximation.
  EXPECT_NEAR(rows[5][2], -36.0, 0.01);
}

TEST(TerrainMap, RejectsDegenerateGrids) {
  const ConstantTerrain flat(0.0);
  const LandingFrame L(0.0, 0.0);
  const auto dir = testing::MakeTempDir("terrain_map_bad");
  EXPECT_THROW(WriteTerrainMap(flat, L, 100.0, 1, dir / "a.csv"), ConfigError);
  EXPECT_THROW(WriteTerrainMap(flat, L, 0.0, 5, dir / "a.csv"), ConfigError);
}

}  // namespace
}  // namespace trnsim

#include "render/terrain_mesh.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "tests/render/camera_test_terrains.h"

namespace trnsim {
namespace {

const LandingFrame& Site() {
  static const LandingFrame L(10.0 * kDegToRad, 20.0 * kDegToRad);
  return L;
}

const testing::LocalFunctionTerrain& Hills() {
  static const testing::LocalFunctionTerrain t(Site(), testing::SmoothHills, 600.0, 1.0, "hills");
  return t;
}

TerrainMeshConfig SmallConfig() {
  TerrainMeshConfig c;
  c.half_width_m = 256.0;
  c.finest_spacing_m = 4.0;
  c.tile_quads = 32;
  return c;
}

TEST(TerrainMesh, FloatVerticesRelativeToTileOriginKeepMillimetres) {
  const TerrainMesh mesh = TerrainMesh::Build(Hills(), Site(), SmallConfig());
  ASSERT_EQ(mesh.tiles().size(), 16u);  // 512 m / 128 m tiles
  const TerrainTile& t = mesh.tiles()[5];
  const TerrainTileLevel& l0 = t.levels[0];
  double worst = 0.0, worst_naive = 0.0;
  for (size_t v = 0; v < (static_cast<size_t>(l0.quads) + 1) * (l0.quads + 1); v += 37) {
    const Eigen::Vector3d rel(l0.vertices[6 * v], l0.vertices[6 * v + 1], l0.vertices[6 * v + 2]);
    const Eigen::Vector3d p_L = t.p_LO_L + rel;
    // The same terrain point straight from the geodesy, in double.
    const Geodetic g = Site().GeodeticOfL(Eigen::Vector3d(p_L.x(), p_L.y(), 0.0));
    const Eigen::Vector3d p_M = Site().ellipsoid().CalcCartesian(
        {g.lat_rad, g.lon_rad, Hills().CalcHeight(g.lat_rad, g.lon_rad)});
    const Eigen::Vector3d expected_L = Site().ToL(p_M);
    worst = std::max(worst, (p_L - expected_L).norm());
    // Storing Moon-fixed coordinates (~1.7e6 m) in float instead:
    worst_naive = std::max(worst_naive, (p_M.cast<float>().cast<double>() - p_M).norm());
  }
  EXPECT_LT(worst, 0.02);  // horizontal drift of h * d / R plus float rounding
  EXPECT_GT(worst_naive, 0.01);
  // The vertex itself is exact to float rounding of a small number.
  const Eigen::Vector3d rel0(l0.vertices[0], l0.vertices[1], l0.vertices[2]);
  EXPECT_LT(rel0.norm(), 200.0);
}

TEST(TerrainMesh, LevelsFollowDistance) {
  const TerrainMesh mesh = TerrainMesh::Build(Hills(), Site(), SmallConfig());
  EXPECT_EQ(mesh.num_levels(), 5);  // 32, 16, 8, 4, 2 quads
  const TerrainTile& t = mesh.tiles()[5];
  const Eigen::Vector3d above = t.box_L.center() + Eigen::Vector3d(0, 0, 50.0);
  const double f = 1000.0;  // pixels
  EXPECT_EQ(mesh.SelectLevel(t, above, f, 1.5), 0);
  int previous = 0;
  for (double d : {100.0, 400.0, 1600.0, 6400.0, 15000.0}) {
    const int k = mesh.SelectLevel(t, t.box_L.center() + Eigen::Vector3d(0, 0, d), f, 1.5);
    EXPECT_GE(k, previous);
    previous = k;
  }
  EXPECT_EQ(previous, 2);  // from 15 km: 16 m posts project to 1.07 px
  // The projected spacing of the chosen level stays within lod_pixels.
  const Eigen::Vector3d p = t.box_L.center() + Eigen::Vector3d(0, 0, 1700.0);
  const double d = t.box_L.exteriorDistance(p);
  const double f2 = 200.0;
  const int k = mesh.SelectLevel(t, p, f2, 1.5);
  EXPECT_GT(k, 0);
  EXPECT_LE(4.0 * (1 << k) * f2 / d, 1.5);
  EXPECT_GT(4.0 * (1 << (k + 1)) * f2 / d, 1.5);
}

TEST(TerrainMesh, GpuBytesAreKnownBeforeBuilding) {
  TerrainMeshConfig c = SmallConfig();
  const TerrainMesh mesh = TerrainMesh::Build(Hills(), Site(), c);
  size_t index_bytes = 0;
  for (int k = 0; k < mesh.num_levels(); ++k) {
    index_bytes += TerrainMesh::MakeLevelIndices(c.tile_quads >> k).size() * 4;
  }
  EXPECT_EQ(TerrainMesh::CalcGpuBytes(c, 4.0), mesh.vertex_bytes() + index_bytes);
  c.detail_radius_m = 100.0;
  const TerrainMesh sparse = TerrainMesh::Build(Hills(), Site(), c);
  EXPECT_LT(sparse.vertex_bytes(), mesh.vertex_bytes());
  int coarse_tiles = 0;
  for (const TerrainTile& t : sparse.tiles()) coarse_tiles += t.first_level > 0;
  EXPECT_GT(coarse_tiles, 0);
}

TEST(TerrainMesh, ExtentBeyondTheTerrainIsClipped) {
  TerrainMeshConfig c = SmallConfig();
  c.half_width_m = 700.0;  // the terrain covers +-600 m
  const TerrainMesh mesh = TerrainMesh::Build(Hills(), Site(), c);
  constexpr double kCoverage_m = 600.0;
  constexpr double kTile_m = 32 * 4.0;
  for (const TerrainTile& t : mesh.tiles()) {
    EXPECT_LE(t.box_L.max().head<2>().cwiseAbs().maxCoeff(), kCoverage_m + 1e-6);
    EXPECT_LE(t.box_L.min().head<2>().cwiseAbs().maxCoeff(), kCoverage_m + 1e-6);
  }
  // Clipped at tile granularity: the mesh still reaches within a tile of the edge.
  EXPECT_GE(mesh.box_L().max().x(), kCoverage_m - kTile_m);
  EXPECT_LE(mesh.box_L().min().y(), -(kCoverage_m - kTile_m));
  EXPECT_LT(mesh.tiles().size(), 12u * 12u);  // the unclipped layout has 12 x 12 tiles
}

TEST(TerrainMesh, BudgetCountsOnlyTheTilesInsideTheTerrain) {
  TerrainMeshConfig c = SmallConfig();
  c.half_width_m = 5000.0;  // far beyond the +-600 m terrain
  c.gpu_memory_budget_mb = 16.0;
  ASSERT_GT(static_cast<double>(TerrainMesh::CalcGpuBytes(c, 4.0)), 16.0 * 1024 * 1024);
  const TerrainMesh mesh = TerrainMesh::Build(Hills(), Site(), c);
  EXPECT_GT(mesh.tiles().size(), 0u);
  EXPECT_LE(mesh.box_L().max().head<2>().maxCoeff(), 600.0 + 1e-6);
}

TEST(TerrainMesh, InvalidConfigIsAConfigErrorNamingTheKey) {
  TerrainMeshConfig c = SmallConfig();
  c.tile_quads = 48;
  try {
    (void)TerrainMesh::Build(Hills(), Site(), c);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "mesh.tile_quads");
  }
}

}  // namespace
}  // namespace trnsim

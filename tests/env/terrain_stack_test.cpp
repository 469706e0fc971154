// The terrain stack: seams without steps, weights, layer access, properties and YAML.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/config.h"
#include "core/errors.h"
#include "env/terrain_stack.h"
#include "tests/env/terrain_properties.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

constexpr double kDeg = kDegToRad;

// A smooth coarse global "DEM": 0.5 deg posts of a few hundred metres of relief.
std::unique_ptr<RasterTerrain> CoarseGlobal() {
  GeoGrid g;
  g.rows = 360;
  g.cols = 720;
  g.lat0_rad = 89.75 * kDeg;
  g.dlat_rad = -0.5 * kDeg;
  g.lon0_rad = 0.25 * kDeg;
  g.dlon_rad = 0.5 * kDeg;
  GeoRaster r(g);
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      r.at(i, j) =
          static_cast<float>(300.0 * std::sin(3 * g.lon_of_col(j)) * std::cos(2 * g.lat_of_row(i)));
    }
  }
  r.Update();
  return std::make_unique<RasterTerrain>(std::move(r), ReferenceSurface::Sphere(1737400.0),
                                         Interpolation::kBicubic, "coarse global");
}

ProceduralTerrainConfig Region(double size_m, double res_m, double base_m, uint64_t seed) {
  ProceduralTerrainConfig c;
  c.site_lat_rad = 5.0 * kDeg;
  c.site_lon_rad = 30.0 * kDeg;
  c.size_east_m = size_m;
  c.size_north_m = size_m;
  c.resolution_m = res_m;
  c.base_height_m = base_m;
  c.seed = seed;
  c.craters.d_max_m = size_m / 10;
  return c;
}

// Largest height jump between samples 0.25 m apart along the parallel through
// the site, from 1.5 half-sizes west of the site to the site.
double MaxJumpAcrossWestSeam(const TerrainSource& t, double half_m) {
  const double lat = 5.0 * kDeg, lon_c = 30.0 * kDeg;
  const double m_per_rad = Ellipsoid::Moon().a() * std::cos(lat);
  double worst = 0, prev = NAN;
  for (double x = -1.5 * half_m; x <= 0.0; x += 0.25) {
    const double h = t.CalcHeight(lat, lon_c + x / m_per_rad);
    if (std::isfinite(prev)) worst = std::max(worst, std::abs(h - prev));
    prev = h;
  }
  return worst;
}

TEST(TerrainStack, ReplaceLayerHasNoStepAtItsSeam) {
  // The local layer stands 20 m above the coarse surface: a raw switch would jump ~20 m.
  const double lat = 5.0 * kDeg, lon = 30.0 * kDeg;
  TerrainStack stack(CoarseGlobal());
  const double base_at_site = stack.base().CalcHeight(lat, lon);  // -840 m: sphere vs ellipsoid
  const auto cfg = Region(1000.0, 2.0, base_at_site + 20.0, 1);
  auto layer = MakeProceduralTerrainSource(cfg);
  const RasterTerrain* raw = layer.get();
  const GeoBox b = raw->bounds();
  const double lon_in = b.lon_min_rad + 1e-9;
  EXPECT_GT(std::abs(raw->CalcHeight(lat, lon_in) - stack.base().CalcHeight(lat, lon_in)), 10.0);
  stack.AddLayer(std::move(layer), {BlendMode::kReplace, 200.0});
  const double jump = MaxJumpAcrossWestSeam(stack, 500.0);
  // Blend-zone slope ~ 20 m * 1.875 / 200 m plus the crater walls: < 0.5 m per 0.25 m step.
  EXPECT_LT(jump, 0.5);
  EXPECT_NEAR(stack.CalcHeight(lat, lon), raw->CalcHeight(lat, lon), 1e-9);  // interior: the layer
  const double far = 30.0 * kDeg + 0.2;  // far outside: the base
  EXPECT_NEAR(stack.CalcHeight(lat, far), stack.base().CalcHeight(lat, far), 1e-9);
  // Just inside the layer edge the stack equals the base to within the weight's t^3.
  const double lon_edge = b.lon_min_rad + 0.01 / (Ellipsoid::Moon().a() * std::cos(lat));
  EXPECT_NEAR(stack.CalcHeight(lat, lon_edge), stack.base().CalcHeight(lat, lon_edge), 1e-3);
}

TEST(TerrainStack, WeightIsSmootherstepOverTheMargin) {
  TerrainStack stack;
  const auto cfg = Region(1000.0, 5.0, 0.0, 2);
  stack.AddLayer(MakeProceduralTerrainSource(cfg), {BlendMode::kAdd, 100.0});
  const GeoBox b = stack.layer(0).bounds();
  const double lat = 5.0 * kDeg;
  const double m = Ellipsoid::Moon().a() * std::cos(lat);
  EXPECT_EQ(stack.CalcLayerWeight(0, lat, b.lon_min_rad - 1e-6), 0.0);
  EXPECT_NEAR(stack.CalcLayerWeight(0, lat, b.lon_min_rad + 50.0 / m), 0.5, 1e-6);
  const double t = 0.25;
  EXPECT_NEAR(stack.CalcLayerWeight(0, lat, b.lon_min_rad + 25.0 / m),
              t * t * t * (10 - 15 * t + 6 * t * t), 1e-6);
  EXPECT_EQ(stack.CalcLayerWeight(0, lat, b.lon_min_rad + 150.0 / m), 1.0);
}

TEST(TerrainStack, NestedProceduralLayersAreContinuousAndExposed) {
  // 20 km at 5 m would be the production layout; the test uses 4 km at 20 m and 1 km at 2 m.
  TerrainStack stack(CoarseGlobal());
  stack.AddLayer(MakeProceduralTerrainSource(Region(4000.0, 20.0, 0.0, 3)), {BlendMode::kAdd, 0.0});
  stack.AddLayer(MakeProceduralTerrainSource(Region(1000.0, 2.0, 0.0, 4)), {BlendMode::kAdd, 0.0});
  const auto info = stack.CalcLayerInfo();
  ASSERT_EQ(info.size(), 3u);
  EXPECT_EQ(info[0].raster, nullptr);  // sphere-referenced base: sample it instead
  ASSERT_NE(info[1].raster, nullptr);
  ASSERT_NE(info[2].raster, nullptr);
  EXPECT_NEAR(info[1].resolution_m, 20.0, 0.05);
  EXPECT_NEAR(info[2].resolution_m, 2.0, 0.01);
  // Default: 10 % of the side of the posts' box (4000 - 20 m, 1000 - 2 m).
  EXPECT_NEAR(info[1].blend_margin_m, 398.0, 0.5);
  EXPECT_NEAR(info[2].blend_margin_m, 99.8, 0.1);
  EXPECT_EQ(info[2].mode, BlendMode::kAdd);
  EXPECT_NEAR(stack.resolution_m(), 2.0, 0.01);
  EXPECT_NEAR(stack.CalcResolutionAt(5.0 * kDeg, 30.0 * kDeg), 2.0, 0.01);
  EXPECT_GT(stack.CalcResolutionAt(5.0 * kDeg, 31.0 * kDeg), 1000.0);
  // The jump per 0.25 m step stays at the level of the terrain's own slopes.
  EXPECT_LT(MaxJumpAcrossWestSeam(stack, 2000.0), 0.5);
  // Sampling the stack onto a grid (for meshes).
  const GeoRaster s = SampleTerrain(stack, MakeLocalGrid(5.0 * kDeg, 30.0 * kDeg, 200, 200, 10));
  EXPECT_EQ(s.CountNoData(), 0);
  EXPECT_NEAR(s.at(10, 10), stack.CalcHeight(s.grid().lat_of_row(10), s.grid().lon_of_col(10)),
              1e-3);
  EXPECT_TRUE(testing::CheckTerrainProperties(
      stack, 400, [&](double lat, double lon) { return stack.CalcResolutionAt(lat, lon); }));
}

TEST(TerrainStack, EllipsoidBaseByDefault) {
  TerrainStack stack;
  EXPECT_EQ(stack.CalcHeight(0.3, 1.0), 0.0);
  EXPECT_TRUE(stack.CalcNormalEnu(0.3, 1.0).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(testing::CheckTerrainProperties(EllipsoidTerrain(), 50));
}

void WriteText(const std::filesystem::path& p, const std::string& s) { std::ofstream(p) << s; }

TEST(TerrainStack, LoadsFromYamlWithRelativePaths) {
  const auto dir = testing::MakeTempDir("yaml");
  // A local DEM next to the YAML file.
  auto local = GenerateProceduralTerrain(Region(600.0, 3.0, 10.0, 9));
  WriteDem(local.raster, dir / "dems" / "local.tif");
  WriteText(dir / "site.yaml", "size_m: [300, 300]\nresolution_m: 3\nseed: 4\n");
  WriteText(dir / "stack.yaml", R"(terrain:
  site: {lat_deg: 5.0, lon_deg: 30.0}
  base: ellipsoid
  layers:
    - procedural: {size_m: [1500, 1500], resolution_m: 15, seed: 2}
      blend_margin_m: 150
    - dem: dems/local.tif
      interpolation: bicubic
    - procedural_file: site.yaml
      mode: add
)");
  const TerrainStackConfig cfg = LoadTerrainStackConfigFile(dir / "stack.yaml");
  ASSERT_EQ(cfg.layers.size(), 3u);
  EXPECT_FALSE(cfg.base.has_value());
  EXPECT_EQ(cfg.layers[0].options.mode, BlendMode::kAdd);
  EXPECT_EQ(cfg.layers[0].options.blend_margin_m, 150.0);
  EXPECT_NEAR(cfg.layers[0].procedural.site_lat_rad, 5.0 * kDeg, 1e-15);  // from terrain.site
  EXPECT_EQ(cfg.layers[1].dem.path, (dir / "dems" / "local.tif").lexically_normal());
  EXPECT_EQ(cfg.layers[1].options.mode, BlendMode::kReplace);
  EXPECT_EQ(cfg.layers[1].dem.interpolation, Interpolation::kBicubic);
  EXPECT_EQ(cfg.layers[2].procedural.resolution_m, 3.0);
  const auto stack = MakeTerrainStack(cfg);
  EXPECT_EQ(stack->num_layers(), 3);
  EXPECT_TRUE(std::isfinite(stack->CalcHeight(5.0 * kDeg, 30.0 * kDeg)));
}

std::string StackError(const std::filesystem::path& dir, const std::string& yaml) {
  WriteText(dir / "bad.yaml", yaml);
  try {
    MakeTerrainStack(LoadTerrainStackConfigFile(dir / "bad.yaml"));
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const DataError& e) {
    return std::string("DataError: ") + e.what();
  }
  return "no error";
}

TEST(TerrainStack, ConfigErrorsNameFileLineAndKey) {
  const auto dir = testing::MakeTempDir("errors");
  auto local = GenerateProceduralTerrain(Region(600.0, 3.0, 10.0, 9));
  WriteDem(local.raster, dir / "local.tif");
  // A site outside a DEM layer.
  std::string m = StackError(
      dir, "terrain:\n  site: {lat_deg: -20, lon_deg: 30}\n  layers:\n    - dem: local.tif\n");
  EXPECT_NE(m.find("bad.yaml:4"), std::string::npos) << m;
  EXPECT_NE(m.find("terrain.layers[0].dem"), std::string::npos) << m;
  EXPECT_NE(m.find("outside DEM"), std::string::npos) << m;
  EXPECT_NE(m.find("local.tif"), std::string::npos) << m;
  // Unknown key in a layer.
  m = StackError(dir, "terrain:\n  layers:\n    - dem: local.tif\n      interp: bicubic\n");
  EXPECT_NE(m.find("bad.yaml:4"), std::string::npos) << m;
  EXPECT_NE(m.find("terrain.layers[0].interp"), std::string::npos) << m;
  // Wrong type / value.
  m = StackError(dir, "terrain:\n  layers:\n    - dem: local.tif\n      blend_margin_m: wide\n");
  EXPECT_NE(m.find("terrain.layers[0].blend_margin_m"), std::string::npos) << m;
  m = StackError(dir, "terrain:\n  layers:\n    - dem: local.tif\n      mode: mix\n");
  EXPECT_NE(m.find("terrain.layers[0].mode"), std::string::npos) << m;
  // Missing DEM file: a DataError naming it.
  m = StackError(dir, "terrain:\n  base: missing.lbl\n");
  EXPECT_NE(m.find("DataError"), std::string::npos) << m;
  EXPECT_NE(m.find("missing.lbl"), std::string::npos) << m;
  // A layer with two kinds.
  m = StackError(dir, "terrain:\n  layers:\n    - {dem: local.tif, procedural_file: x.yaml}\n");
  EXPECT_NE(m.find("exactly one"), std::string::npos) << m;
}

TEST(TerrainStack, Ldem4BaseWithProceduralSite) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.IMG");
  TerrainStack stack(
      LoadDem(testing::SharedDataDir() / "moon" / "LDEM_4.LBL", Interpolation::kBicubic));
  stack.AddLayer(MakeProceduralTerrainSource(Region(2000.0, 4.0, 0.0, 5)), {BlendMode::kAdd, 0.0});
  const double lat = 5.0 * kDeg, lon = 30.0 * kDeg;
  // Procedural detail rides on the LOLA surface: within its relief of the base.
  EXPECT_NEAR(stack.CalcHeight(lat, lon), stack.base().CalcHeight(lat, lon), 60.0);
  EXPECT_LT(MaxJumpAcrossWestSeam(stack, 1000.0), 0.5);
}

}  // namespace
}  // namespace trnsim

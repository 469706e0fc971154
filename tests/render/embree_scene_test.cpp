// Tests of the Embree scene (render/embree_scene.h) against closed forms.

#include "render/embree_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "core/rng.h"
#include "env/geo_raster.h"
#include "env/procedural.h"
#include "env/terrain_stack.h"
#include "render/ray_march.h"
#include "render/scene_renderer.h"
#include "tests/render/lidar_terrain_doubles.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::HoleyTerrain;
using testing::PlaneTerrainM;
using testing::SphereTerrainM;

constexpr double kRangeTol_m = 1e-3;  // the requirement: exact to < 1 mm
constexpr double kRefinedTol_m = 1e-5;
constexpr double kDeg = kPi / 180.0;

GeoBox BoxAround(double lat, double lon, double half_rad) {
  return {lat - half_rad, lat + half_rad, lon - half_rad, lon + half_rad, false};
}

// A smooth crater of known profile: h = -depth exp(-r^2 / (2 sigma^2)), r in the
// site's local tangent metric.
class GaussianCrater : public TerrainSource {
 public:
  GaussianCrater(double lat0, double lon0, double depth_m, double sigma_m)
      : lat0_(lat0), lon0_(lon0), depth_m_(depth_m), sigma_m_(sigma_m) {}
  double CalcHeight(double lat, double lon) const override {
    const double a = Ellipsoid::Moon().a();
    const double x = (lon - lon0_) * a * std::cos(lat0_), y = (lat - lat0_) * a;
    return -depth_m_ * std::exp(-(x * x + y * y) / (2 * sigma_m_ * sigma_m_));
  }
  bool Covers(double, double) const override { return true; }
  GeoBox bounds() const override { return BoxAround(lat0_, lon0_, 0.0005); }
  double resolution_m() const override { return 20.0; }
  std::string description() const override { return "gaussian crater"; }

 private:
  double lat0_, lon0_, depth_m_, sigma_m_;
};

Eigen::Vector3d RandomDownDir(const LandingFrame& L, Rng* rng, double max_off_nadir_rad) {
  const double off = max_off_nadir_rad * std::sqrt(rng->Uniform());
  const double az = 2 * kPi * rng->Uniform();
  const Eigen::Vector3d d_L(std::sin(off) * std::cos(az), std::sin(off) * std::sin(az),
                            -std::cos(off));
  return L.R_ML() * d_L;
}

TEST(EmbreeScene, PlaneRangesAreExactToSubMillimetre) {
  const LandingFrame L(10 * kDeg, 20 * kDeg);
  // A plane tilted 10 deg, 30 m above the site.
  const Eigen::Vector3d n_L(std::sin(10 * kDeg), 0.0, std::cos(10 * kDeg));
  const PlaneTerrainM plane(L.R_ML() * n_L, L.ToM({0, 0, 30}),
                            BoxAround(L.lat_rad(), L.lon_rad(), 0.002), 50.0);
  for (SurfaceModel model : {SurfaceModel::kBilinear, SurfaceModel::kTriangles}) {
    EmbreeSceneConfig cfg;
    cfg.surface = model;
    cfg.refine_tolerance_m = 0.0;  // refine every hit
    const EmbreeScene scene(plane, PlanSceneLayers(plane, L, {{2000.0, 4.0}}), cfg);
    const EmbreeScene fast(plane, PlanSceneLayers(plane, L, {{2000.0, 4.0}}));  // defaults
    Rng rng(7);
    double max_err = 0.0;
    int hits = 0;
    for (int i = 0; i < 400; ++i) {
      Ray ray;
      const double alt = 35.0 + 5000.0 * rng.Uniform();
      ray.origin_M = L.ToM({rng.Uniform(-500, 500), rng.Uniform(-500, 500), alt});
      ray.dir_M = RandomDownDir(L, &rng, 30 * kDeg);
      const double expect = plane.Range(ray.origin_M, ray.dir_M);
      const RayHit hit = scene.CastRay(ray);
      ASSERT_TRUE(hit.hit) << i;
      ++hits;
      max_err = std::max(max_err, std::abs(hit.range_m - expect));
      EXPECT_NEAR(fast.CastRay(ray).range_m, expect, kRangeTol_m);
      EXPECT_NEAR((hit.p_MQ_M - (ray.origin_M + expect * ray.dir_M)).norm(), 0.0, kRangeTol_m);
      EXPECT_GT(hit.normal_M.dot(L.R_ML() * n_L), 0.99999);
    }
    EXPECT_EQ(hits, 400);
    EXPECT_LT(max_err, kRangeTol_m) << SurfaceModelToString(model);
    // The double refinement, not Embree's float range (~1e-4 m off at 5 km), decides.
    EXPECT_LT(max_err, kRefinedTol_m) << SurfaceModelToString(model);
  }
}

TEST(EmbreeScene, SphereFromHundredKilometresAndTenMetresHitsTheRightLayer) {
  const LandingFrame L(-20 * kDeg, 45 * kDeg);
  const double radius = MoonConstants::kLolaSphereRadius_m;
  const SphereTerrainM sphere(radius, BoxAround(L.lat_rad(), L.lon_rad(), 1.5 * kDeg), 1000.0);
  const std::vector<SceneLayer> layers = PlanSceneLayers(sphere, L, {{1000.0, 5.0}});
  ASSERT_EQ(layers.size(), 2u);
  const EmbreeScene scene(sphere, layers);
  EXPECT_EQ(scene.stats().layers, 2);
  EXPECT_GT(scene.stats().embree_bytes, 0);
  EXPECT_GT(scene.stats().build_time_s, 0.0);
  auto check = [&](const Eigen::Vector3d& p_LO_L, const Eigen::Vector3d& d_L, int layer) {
    Ray ray;
    ray.origin_M = L.ToM(p_LO_L);
    ray.dir_M = (L.R_ML() * d_L).normalized();
    const RayHit hit = scene.CastRay(ray);
    ASSERT_TRUE(hit.hit);
    EXPECT_NEAR(hit.range_m, sphere.Range(ray.origin_M, ray.dir_M), kRangeTol_m)
        << p_LO_L.transpose();
    EXPECT_EQ(hit.layer, layer);
    EXPECT_NEAR(hit.p_MQ_M.norm(), radius, kRangeTol_m);
  };
  // 100 km up, 25 km from the site: the coarse layer.
  check({25000, -10000, 100000}, {0.05, 0.02, -1}, 0);
  // 100 km up above the site: the fine layer.
  check({0, 0, 100000}, {0.001, -0.002, -1}, 1);
  // 10 m above the surface near the site, slanted: the fine layer.
  const double h_site = sphere.CalcHeight(L.lat_rad(), L.lon_rad());
  check({100, 50, h_site + 10}, {0.3, 0.1, -1}, 1);
  check({-300, 250, h_site + 12}, {-0.5, 0.0, -1}, 1);
  // A packet of rays over both layers agrees with the closed form too.
  std::vector<Ray> rays;
  Rng rng(3);
  for (int i = 0; i < 300; ++i) {
    Ray r;
    // Landing within 38 km of the site: inside the coarse layer (+-1.5 deg).
    r.origin_M =
        L.ToM({rng.Uniform(-20000, 20000), rng.Uniform(-20000, 20000), rng.Uniform(10, 100000)});
    r.dir_M = RandomDownDir(L, &rng, 10 * kDeg);
    rays.push_back(r);
  }
  std::vector<RayHit> hits;
  scene.CastRays(rays, &hits);
  for (size_t i = 0; i < rays.size(); ++i) {
    const double expect = sphere.Range(rays[i].origin_M, rays[i].dir_M);
    ASSERT_TRUE(hits[i].hit) << i;
    EXPECT_NEAR(hits[i].range_m, expect, kRangeTol_m) << i;
  }
}

TEST(EmbreeScene, GaussianCraterMatchesItsProfileAndTheRayMarch) {
  const LandingFrame L(5 * kDeg, -30 * kDeg);
  const double depth = 20.0, sigma = 100.0;
  const GaussianCrater crater(L.lat_rad(), L.lon_rad(), depth, sigma);
  const EmbreeScene scene(crater, PlanSceneLayers(crater, L, {{600.0, 1.0}}));
  const Ellipsoid& e = Ellipsoid::Moon();
  // Along the ellipsoid normal at (lat, lon) the range is alt - h(lat, lon).
  double max_err = 0.0;
  for (int i = -20; i <= 20; ++i) {
    const double x = 15.0 * i + 0.37;
    const Geodetic g = L.GeodeticOfL({x, 0.3 * x, 0.0});
    const double alt = 250.0;
    Ray ray;
    ray.origin_M = e.CalcCartesian({g.lat_rad, g.lon_rad, alt});
    ray.dir_M = -e.CalcNormal(g.lat_rad, g.lon_rad);
    const RayHit hit = scene.CastRay(ray);
    ASSERT_TRUE(hit.hit);
    const double expect = alt - crater.CalcHeight(g.lat_rad, g.lon_rad);
    max_err = std::max(max_err, std::abs(hit.range_m - expect));
  }
  EXPECT_LT(max_err, kRangeTol_m);
  // The floor is `depth` below the surroundings.
  {
    Ray ray;
    ray.origin_M = L.ToM({0, 0, 100});
    ray.dir_M = -L.R_ML().col(2);
    EXPECT_NEAR(scene.CastRay(ray).range_m, 100 + depth, kRangeTol_m);
  }
  // Slant rays: Embree and the ray-march (on the analytic surface) agree.
  const TerrainRayMarcher march(crater);
  Rng rng(11);
  for (int i = 0; i < 50; ++i) {
    Ray ray;
    ray.origin_M = L.ToM({rng.Uniform(-150, 150), rng.Uniform(-150, 150), 300});
    ray.dir_M = RandomDownDir(L, &rng, 35 * kDeg);
    const RayHit a = scene.CastRay(ray), b = march.CastRay(ray);
    ASSERT_TRUE(a.hit && b.hit);
    EXPECT_NEAR(a.range_m, b.range_m, 1e-2);
  }
}

TEST(EmbreeScene, HolesAndMissesAreValues) {
  const LandingFrame L(0.0, 0.0);
  const PlaneTerrainM plane(L.R_ML().col(2), L.ToM({0, 0, 0}), BoxAround(0, 0, 0.001), 5.0);
  const double hole_rad = 100.0 / Ellipsoid::Moon().a();
  const HoleyTerrain holey(plane, 0.0, 0.0, hole_rad);
  const EmbreeScene scene(holey, PlanSceneLayers(holey, L, {}));
  EXPECT_GT(scene.stats().hole_cells, 0);
  Ray ray;
  ray.origin_M = L.ToM({0, 0, 500});
  ray.dir_M = -L.R_ML().col(2);
  EXPECT_FALSE(scene.CastRay(ray).hit);  // through the hole: nothing behind
  ray.origin_M = L.ToM({400, 0, 500});
  RayHit hit = scene.CastRay(ray);
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 500.0, kRangeTol_m);
  ray.max_range_m = 499.0;  // too short
  EXPECT_FALSE(scene.CastRay(ray).hit);
  ray.max_range_m = std::numeric_limits<double>::infinity();
  ray.dir_M = L.R_ML().col(2);  // up
  hit = scene.CastRay(ray);
  EXPECT_FALSE(hit.hit);
  EXPECT_TRUE(std::isnan(hit.range_m));
  ray.dir_M = Eigen::Vector3d::Zero();
  EXPECT_FALSE(scene.CastRay(ray).hit);
  ray.origin_M = L.ToM({50000, 0, 500});  // outside the coverage
  ray.dir_M = -L.R_ML().col(2);
  EXPECT_FALSE(scene.CastRay(ray).hit);
}

TEST(EmbreeScene, PacketsAndThreadsAgreeWithSingleRays) {
  const LandingFrame L(30 * kDeg, 100 * kDeg);
  const GaussianCrater crater(L.lat_rad(), L.lon_rad(), 10.0, 50.0);
  const EmbreeScene scene(crater, PlanSceneLayers(crater, L, {{400.0, 2.0}}));
  std::vector<Ray> rays;
  Rng rng(5);
  for (int i = 0; i < 5000; ++i) {
    Ray r;
    r.origin_M = L.ToM({rng.Uniform(-100, 100), rng.Uniform(-100, 100), 200});
    r.dir_M = RandomDownDir(L, &rng, 25 * kDeg);
    rays.push_back(r);
  }
  std::vector<RayHit> one, two;
  scene.CastRays(rays, &one, 1);
  scene.CastRays(rays, &two, 2);
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_TRUE(one[i].hit);
    EXPECT_EQ(one[i].range_m, two[i].range_m);  // bitwise: same path
    // Packets and single rays may differ by float rounding where Embree's
    // answer is kept (its bound is below refine_tolerance_m).
    EXPECT_NEAR(one[i].range_m, scene.CastRay(rays[i]).range_m, 1e-4);
  }
}

TEST(EmbreeScene, BatchesAndShadowQueriesAgreeWithSingleRays) {
  const LandingFrame L(30 * kDeg, 100 * kDeg);
  const GaussianCrater crater(L.lat_rad(), L.lon_rad(), 10.0, 50.0);
  const EmbreeScene scene(crater, PlanSceneLayers(crater, L, {{400.0, 2.0}}));
  std::vector<Ray> rays;
  Rng rng(9);
  for (int i = 0; i < 3001; ++i) {  // not a multiple of 16: a partial last packet
    Ray r;
    r.origin_M = L.ToM({rng.Uniform(-100, 100), rng.Uniform(-100, 100), 200});
    r.dir_M = RandomDownDir(L, &rng, 25 * kDeg);
    rays.push_back(r);
  }
  std::vector<RayHit> batch(rays.size());
  scene.CastRayBatch(rays, batch, NormalDetail::kShading);
  // Shadow rays from just above each hit toward a low sun in the east; also
  // some with a max range short of the far rim.
  const Eigen::Vector3d to_sun_M =
      L.R_ML() * Eigen::Vector3d(std::cos(5 * kDeg), 0.0, std::sin(5 * kDeg));
  std::vector<Ray> shadow;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RayHit single = scene.CastRay(rays[i]);
    ASSERT_TRUE(batch[i].hit);
    EXPECT_NEAR(batch[i].range_m, single.range_m, 1e-4);
    EXPECT_NEAR(batch[i].normal_M.dot(single.normal_M), 1.0, 1e-9);
    // The smooth normal is close to the face normal on this gentle crater.
    ASSERT_TRUE(batch[i].shading_normal_M.allFinite());
    EXPECT_NEAR(batch[i].shading_normal_M.norm(), 1.0, 1e-6);  // float post normals
    EXPECT_GT(batch[i].shading_normal_M.dot(single.normal_M), std::cos(2 * kDeg));
    EXPECT_FALSE(single.shading_normal_M.allFinite());  // only asked for in batches
    Ray s;
    s.origin_M = single.p_MQ_M + 0.02 * single.normal_M;
    s.dir_M = to_sun_M;
    s.max_range_m = i % 3 == 0 ? 20.0 : std::numeric_limits<double>::infinity();
    shadow.push_back(s);
  }
  std::vector<uint8_t> occluded(shadow.size());
  scene.CalcOccludedBatch(shadow, occluded);
  int shadowed = 0, differ = 0;
  for (size_t i = 0; i < shadow.size(); ++i) {
    // Float occlusion vs the refined hit: they may differ only for a ray
    // grazing the rim or ending within a millimetre of it.
    differ += (occluded[i] != 0) != scene.CastRay(shadow[i]).hit ? 1 : 0;
    shadowed += occluded[i];
  }
  EXPECT_LE(differ, 3);
  EXPECT_GT(shadowed, 100);  // the western half of the bowl is in shadow
  EXPECT_LT(shadowed, static_cast<int>(shadow.size()) - 100);
}

// Shading normals come from each tile's post normals, computed when a ray
// first hits the tile: they are continuous across tile edges, close to the
// surface's own normal, and the same bits whichever tile is hit first.
TEST(EmbreeScene, ShadingNormalsAreContinuousAcrossTilesAndIndependentOfOrder) {
  const LandingFrame L(30 * kDeg, 100 * kDeg);
  const GaussianCrater crater(L.lat_rad(), L.lon_rad(), 10.0, 50.0);
  EmbreeSceneConfig config;
  config.tile_cells = 16;  // 32 m tiles on 2 m posts: the line below crosses many
  const std::vector<SceneLayer> layers = PlanSceneLayers(crater, L, {{400.0, 2.0}});
  const EmbreeScene scene(crater, layers, config);
  const EmbreeScene fresh(crater, layers, config);
  ASSERT_GT(scene.stats().tiles, 100);
  // Vertical rays every 5 cm along a line through the crater's flank.
  std::vector<Ray> rays;
  for (double x = -120.0; x <= 120.0; x += 0.05) {
    Ray r;
    r.origin_M = L.ToM({x, 0.37 * x + 11.0, 100.0});
    r.dir_M = -L.ToM({x, 0.37 * x + 11.0, 0.0}).normalized();
    rays.push_back(r);
  }
  std::vector<RayHit> hits(rays.size());
  scene.CastRayBatch(rays, hits, NormalDetail::kShading);
  // The fresh scene meets its tiles in the reverse order.
  std::vector<Ray> reversed(rays.rbegin(), rays.rend());
  std::vector<RayHit> reversed_hits(rays.size());
  fresh.CastRayBatch(reversed, reversed_hits, NormalDetail::kShading);
  const double a = Ellipsoid::Moon().a();
  double worst_step = 0.0, worst_truth = 0.0;
  for (size_t i = 0; i < hits.size(); ++i) {
    ASSERT_TRUE(hits[i].hit);
    const Eigen::Vector3d& n = hits[i].shading_normal_M;
    const Eigen::Vector3d& n_rev = reversed_hits[hits.size() - 1 - i].shading_normal_M;
    ASSERT_TRUE(n.allFinite());
    EXPECT_EQ(n.x(), n_rev.x());
    EXPECT_EQ(n.y(), n_rev.y());
    EXPECT_EQ(n.z(), n_rev.z());
    if (i > 0) {
      worst_step =
          std::max(worst_step, std::acos(std::min(1.0, n.dot(hits[i - 1].shading_normal_M))));
    }
    // The crater's normal: h(x, y) = -d exp(-r^2 / 2 s^2) in the site's tangent plane.
    const Eigen::Vector3d p_L = L.ToL(hits[i].p_MQ_M);
    const double r2 = p_L.x() * p_L.x() + p_L.y() * p_L.y();
    const double dh_dr2 = 10.0 / (2 * 50.0 * 50.0) * std::exp(-r2 / (2 * 50.0 * 50.0));
    const Eigen::Vector3d up_L =
        Eigen::Vector3d(-2 * p_L.x() * dh_dr2, -2 * p_L.y() * dh_dr2, 1.0).normalized();
    // L's up differs from the ellipsoid normal at the hit by its distance / a.
    const double tilt = std::hypot(p_L.x(), p_L.y()) / a;
    worst_truth = std::max(worst_truth, std::acos(std::min(1.0, n.dot(L.R_ML() * up_L))) - tilt);
  }
  // 5 cm steps on a flank of <= 7 deg of slope over 2 m cells: the
  // interpolated normal moves by far less than a degree per step.
  EXPECT_LT(worst_step, 0.05 * kDeg);
  EXPECT_LT(worst_truth, 0.1 * kDeg);
}

ProceduralTerrainConfig SmallProcedural(const LandingFrame& L, double size_m, double res_m) {
  ProceduralTerrainConfig c;
  c.site_lat_rad = L.lat_rad();
  c.site_lon_rad = L.lon_rad();
  c.size_east_m = c.size_north_m = size_m;
  c.resolution_m = res_m;
  c.seed = 42;
  c.craters.d_max_m = 60.0;
  c.roughness.rms_m = 0.3;
  c.roughness.reference_scale_m = 50.0;
  return c;
}

// Both casters see the same surface: the raster's bilinear interpolation
// (Embree's layer sits on the raster's own posts and refines on the bilinear
// patch), so they agree far below the 1 cm the issue asks for.
TEST(EmbreeScene, AgreesWithTheRayMarchOnOneMetreProceduralTerrain) {
  const LandingFrame L(-8 * kDeg, 12 * kDeg);
  const std::unique_ptr<RasterTerrain> terrain =
      MakeProceduralTerrainSource(SmallProcedural(L, 400.0, 1.0));
  const std::vector<SceneLayer> layers = PlanSceneLayers(*terrain, L, {});
  ASSERT_EQ(layers.size(), 1u);
  EXPECT_EQ(layers[0].grid.rows, terrain->raster().rows());  // native posts
  EmbreeSceneConfig cfg;
  cfg.surface = SurfaceModel::kBilinear;
  const EmbreeScene scene(*terrain, layers, cfg);
  const TerrainRayMarcher march(*terrain);
  Rng rng(21);
  double max_diff = 0.0;
  int compared = 0;
  for (int i = 0; i < 300; ++i) {
    Ray ray;
    ray.origin_M = L.ToM({rng.Uniform(-120, 120), rng.Uniform(-120, 120), rng.Uniform(20, 80)});
    ray.dir_M = RandomDownDir(L, &rng, 30 * kDeg);
    const RayHit a = scene.CastRay(ray), b = march.CastRay(ray);
    ASSERT_EQ(a.hit, b.hit) << i;
    if (!a.hit) continue;
    ++compared;
    max_diff = std::max(max_diff, std::abs(a.range_m - b.range_m));
  }
  EXPECT_GT(compared, 250);
  EXPECT_LT(max_diff, 1e-2);
  EXPECT_LT(max_diff, 1e-3);  // in fact the march's own tolerance
}

TEST(EmbreeScene, TerrainStackLayersFromOrbitToTouchdown) {
  const LandingFrame L(3 * kDeg, 23.5 * kDeg);
  auto stack = std::make_unique<TerrainStack>();
  stack->AddLayer(MakeProceduralTerrainSource(SmallProcedural(L, 2000.0, 4.0)),
                  {BlendMode::kAdd, 200.0});
  const std::vector<SceneLayer> layers = PlanSceneLayers(*stack, L, {}, 0.5);
  ASSERT_EQ(layers.size(), 2u);
  EmbreeSceneConfig cfg;
  cfg.surface = SurfaceModel::kBilinear;
  const EmbreeScene scene(*stack, layers, cfg);
  const TerrainRayMarcher march(*stack);
  // From 100 km straight down onto the site: the fine layer.
  Ray ray;
  ray.origin_M = L.ToM({10, -20, 100000});
  ray.dir_M = -L.R_ML().col(2);
  RayHit a = scene.CastRay(ray);
  ASSERT_TRUE(a.hit);
  EXPECT_EQ(a.layer, 1);
  EXPECT_NEAR(a.range_m, march.CastRay(ray).range_m, 1e-2);
  // From 100 km, 300 km away: the global base (the bare ellipsoid).
  ray.origin_M = L.ToM({300000, 0, 100000});
  ray.dir_M = -Ellipsoid::Moon().CalcNormal(L.lat_rad(), L.lon_rad() + 300000.0 / 1738000.0);
  a = scene.CastRay(ray);
  ASSERT_TRUE(a.hit);
  EXPECT_EQ(a.layer, 0);
  EXPECT_NEAR(a.range_m, march.CastRay(ray).range_m, 1e-2);
  // 10 m above the ground near the site, slanted.
  const double h = stack->CalcHeight(L.lat_rad(), L.lon_rad());
  ray.origin_M = L.ToM({5, 5, h + 10});
  ray.dir_M = L.R_ML() * Eigen::Vector3d(0.3, -0.2, -1).normalized();
  a = scene.CastRay(ray);
  ASSERT_TRUE(a.hit);
  EXPECT_EQ(a.layer, 1);
  EXPECT_NEAR(a.range_m, march.CastRay(ray).range_m, 1e-2);
}

// A scene cut to one view (EmbreeSceneConfig::view_crop) gives that view's
// primary and shadow rays what the whole scene gives them, shadows cast from
// outside the field included.
TEST(EmbreeScene, ASceneCutToAViewKeepsItsHitsAndItsShadowCasters) {
  const LandingFrame L(-20 * kDeg, 40 * kDeg);
  // 2 km at 1 m posts: rolling ground, and a ridge 25 m high 350 m west of the
  // site, outside a nadir field 300 m up.
  GeoRaster raster(MakeLocalGrid(L.lat_rad(), L.lon_rad(), 2000.0, 2000.0, 1.0));
  for (int r = 0; r < raster.rows(); ++r) {
    for (int c = 0; c < raster.cols(); ++c) {
      const Eigen::Vector3d p = L.ToL(Ellipsoid::Moon().CalcCartesian(
          {raster.grid().lat_of_row(r), raster.grid().lon_of_col(c), 0.0}));
      const double ridge = 25.0 * std::exp(-std::pow((p.x() + 350.0) / 10.0, 2));
      raster.at(r, c) =
          static_cast<float>(2.0 * std::sin(p.x() / 37.0) * std::cos(p.y() / 23.0) + ridge);
    }
  }
  const RasterTerrain terrain(std::move(raster), ReferenceSurface::None(), Interpolation::kBilinear,
                              "ridge");
  const EmbreeScene whole(terrain, PlanSceneLayers(terrain, L, {}));
  // The sun 5 deg up in the west: the ridge's shadow reaches ~290 m east of it.
  const Eigen::Vector3d to_sun_M =
      L.R_ML() * Eigen::Vector3d(-std::cos(5 * kDeg), 0.0, std::sin(5 * kDeg));
  const double tan_half = std::tan(15 * kDeg);
  struct Case {
    Eigen::Vector3d p_L;
    double pitch_deg;  // toward the west
    bool ridge_shadow;
  };
  for (const Case& k :
       {Case{{0.0, 0.0, 300.0}, 0.0, true}, Case{{0.0, 0.0, 300.0}, -40.0, false}}) {
    SCOPED_TRACE(k.pitch_deg);
    const Pose X_MC = L.X_ML() * MakeViewPoseInL(k.p_L, 0.0, k.pitch_deg * kDeg, 0.0);
    SceneViewCrop v;
    v.p_MC_M = X_MC.translation();
    v.R_MC = X_MC.linear();
    v.tan_x_min = v.tan_y_min = -tan_half;
    v.tan_x_max = v.tan_y_max = tan_half;
    v.to_sun_M = to_sun_M;
    EmbreeSceneConfig cfg;
    cfg.view_crop = v;
    const EmbreeScene cut(terrain, PlanSceneLayers(terrain, L, {}), cfg);
    EXPECT_GT(cut.stats().cropped_posts, whole.stats().posts / 2);
    EXPECT_EQ(cut.stats().posts + cut.stats().cropped_posts, whole.stats().posts);

    std::vector<Ray> rays;
    constexpr int kSide = 96;
    for (int i = 0; i < kSide; ++i) {
      for (int j = 0; j < kSide; ++j) {
        Ray r;
        r.origin_M = X_MC.translation();
        r.dir_M = (X_MC.linear() * Eigen::Vector3d(tan_half * (2.0 * (j + 0.5) / kSide - 1.0),
                                                   tan_half * (2.0 * (i + 0.5) / kSide - 1.0), 1.0))
                      .normalized();
        rays.push_back(r);
      }
    }
    std::vector<RayHit> a(rays.size()), b(rays.size());
    whole.CastRayBatch(rays, a, NormalDetail::kGeometric);
    cut.CastRayBatch(rays, b, NormalDetail::kGeometric);
    std::vector<Ray> shadow;
    double min_x = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < rays.size(); ++i) {
      ASSERT_TRUE(a[i].hit);
      ASSERT_TRUE(b[i].hit) << i;
      ASSERT_NEAR(a[i].range_m, b[i].range_m, 1e-4 * a[i].range_m) << i;
      min_x = std::min(min_x, L.ToL(a[i].p_MQ_M).x());
      Ray s;
      s.origin_M = a[i].p_MQ_M + 0.02 * a[i].normal_M;
      s.dir_M = to_sun_M;
      shadow.push_back(s);
    }
    EXPECT_GT(min_x, -300.0);  // the ridge is outside the field
    std::vector<uint8_t> oa(shadow.size()), ob(shadow.size());
    whole.CalcOccludedBatch(shadow, oa);
    cut.CalcOccludedBatch(shadow, ob);
    int shadowed = 0, differ = 0;
    for (size_t i = 0; i < shadow.size(); ++i) {
      shadowed += oa[i];
      differ += oa[i] != ob[i] ? 1 : 0;
    }
    EXPECT_LE(differ, 2);
    if (k.ridge_shadow) {  // the ridge's shadow covers the field's western part
      EXPECT_GT(shadowed, static_cast<int>(rays.size()) / 20);
      EXPECT_LT(shadowed, static_cast<int>(rays.size()) * 19 / 20);
    }
  }
}

TEST(EmbreeScene, BadLayersAreConfigErrors) {
  const LandingFrame L(0.0, 0.0);
  const PlaneTerrainM plane(L.R_ML().col(2), L.ToM({0, 0, 0}), BoxAround(0, 0, 0.001), 50.0);
  EXPECT_THROW(EmbreeScene(plane, {}), ConfigError);
  EmbreeSceneConfig cfg;
  cfg.max_posts = 100;
  EXPECT_THROW(EmbreeScene(plane, PlanSceneLayers(plane, L, {}), cfg), ConfigError);
  EXPECT_EQ(StringToSurfaceModel(SurfaceModelToString(SurfaceModel::kTriangles)),
            SurfaceModel::kTriangles);
  EXPECT_THROW(StringToSurfaceModel("quads"), ConfigError);
}

}  // namespace
}  // namespace trnsim

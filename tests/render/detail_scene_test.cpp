// The frame scene over a world (render/detail_scene.h): inside its prism it
// is the rings' surface, outside it the outer scene's; shadows are not cast
// by the coarse surface under the rings; Prepare() keeps or rebuilds rings as
// the view asks; a view near the pole works. The ray march's levels of detail
// (render/ray_march.h) meet the same surface as the full march.

#include "render/detail_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "env/moon.h"
#include "env/terrain_stack.h"
#include "env/world_detail.h"
#include "render/embree_scene.h"
#include "render/ray_march.h"

namespace trnsim {
namespace {

constexpr double kDeg = kPi / 180.0;

std::unique_ptr<TerrainStack> MakeWorld(double lat_deg, double lon_deg) {
  WorldDetailConfig c;
  c.site_lat_rad = lat_deg * kDeg;
  c.site_lon_rad = lon_deg * kDeg;
  c.size_east_m = 12000.0;
  c.size_north_m = 12000.0;
  c.finest_m = 0.25;
  c.seed = 11;
  c.craters.d_max_m = 100.0;
  c.rocks.d_max_m = 2.0;
  c.roughness.reference_scale_m = 100.0;
  c.roughness.rms_m = 0.5;
  c.cache_mb = 64;
  auto stack = std::make_unique<TerrainStack>();
  stack->AddLayer(std::make_unique<WorldDetailTerrain>(c), {BlendMode::kAdd, 1000.0});
  return stack;
}

struct World {
  std::unique_ptr<TerrainStack> terrain;
  std::unique_ptr<LandingFrame> L;
  std::unique_ptr<EmbreeScene> outer;
};

World MakeScenes(double lat_deg, double lon_deg) {
  World w;
  w.terrain = MakeWorld(lat_deg, lon_deg);
  w.L = std::make_unique<LandingFrame>(lat_deg * kDeg, lon_deg * kDeg);
  // The outer scene at coarse posts (~24 m over the detail's box).
  w.outer = std::make_unique<EmbreeScene>(*w.terrain,
                                          PlanSceneLayers(*w.terrain, *w.L, {}, 1.0, 250'000));
  return w;
}

// Two rings (ring 1 8x coarser and wider): the prism's edge within the
// 12 km world.
DetailSceneConfig TwoRings() {
  DetailSceneConfig c;
  c.rings = 2;
  c.width_ratio = 8.0;
  return c;
}

Ray RayFromL(const LandingFrame& L, const Eigen::Vector3d& from_L, const Eigen::Vector3d& to_L) {
  Ray r;
  r.origin_M = L.ToM(from_L);
  r.dir_M = (L.ToM(to_L) - r.origin_M).normalized();
  return r;
}

TEST(DetailScene, InsideItsPrismItIsTheRingsSurfaceAndOutsideTheOuterScenes) {
  World w = MakeScenes(5.0, 30.0);
  DetailScene scene(*w.terrain, *w.outer, TwoRings());
  const DetailView view{5.0 * kDeg, 30.0 * kDeg, 150.0, 1.0};
  ASSERT_TRUE(scene.Prepare(view));
  ASSERT_GT(scene.inner_half_width_m(), 150.0);
  // The rings alone, as their own scene: the reference inside the prism
  // (within the scenes' 1 mm refine tolerance: the composite casts packets).
  const EmbreeScene rings(*w.terrain, scene.layers());
  int inside = 0, outside = 0;
  for (int i = -6; i <= 6; ++i) {
    for (int j = -6; j <= 6; ++j) {
      const Eigen::Vector3d target(40.0 * i, 40.0 * j, 0.0);
      const Ray r = RayFromL(*w.L, target + Eigen::Vector3d(5.0, 3.0, 400.0), target);
      const RayHit got = scene.CastRay(r), want = rings.CastRay(r);
      ASSERT_TRUE(got.hit && want.hit) << i << " " << j;
      EXPECT_NEAR(got.range_m, want.range_m, 1e-3) << i << " " << j;
      ++inside;
    }
  }
  // Far outside the prism (3 km away): the outer scene's surface.
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d target(3000.0 + 50.0 * i, -2000.0, 0.0);
    const Ray r = RayFromL(*w.L, target + Eigen::Vector3d(0.0, 0.0, 500.0), target);
    const RayHit got = scene.CastRay(r), want = w.outer->CastRay(r);
    ASSERT_TRUE(got.hit && want.hit);
    EXPECT_NEAR(got.range_m, want.range_m, 1e-3);
    ++outside;
  }
  EXPECT_EQ(inside, 169);
  EXPECT_EQ(outside, 8);
  // The rings hold detail the outer scene leaves out: their surfaces differ
  // under the prism (which the composite never shows).
  double diff2 = 0.0;
  for (int i = -10; i <= 10; ++i) {
    const Eigen::Vector3d t(7.0 * i, 3.0 * i, 0.0);
    const Ray r = RayFromL(*w.L, t + Eigen::Vector3d(0.0, 0.0, 300.0), t);
    const double d = rings.CastRay(r).range_m - w.outer->CastRay(r).range_m;
    diff2 += d * d;
  }
  EXPECT_GT(std::sqrt(diff2 / 21.0), 0.05);
}

TEST(DetailScene, ARayFromOutsideThePrismMeetsTheRingsWhereItEntersThem) {
  World w = MakeScenes(5.0, 30.0);
  DetailScene scene(*w.terrain, *w.outer);
  ASSERT_TRUE(scene.Prepare({5.0 * kDeg, 30.0 * kDeg, 150.0, 1.0}));
  ASSERT_EQ(scene.layers().size(), 3u);  // the default: three rings
  const EmbreeScene rings(*w.terrain, scene.layers());
  // From 2 km east, 600 m up, down to points inside the prism: the outer
  // scene sees nothing in between (the ray stays high above the ground until
  // it is inside), so the hit is the rings'.
  int n = 0;
  for (int i = -3; i <= 3; ++i) {
    const Eigen::Vector3d target(20.0 * i, 15.0 * i, 0.0);
    const Ray r = RayFromL(*w.L, Eigen::Vector3d(2000.0, 0.0, 1500.0), target);
    const RayHit got = scene.CastRay(r), want = rings.CastRay(r);
    ASSERT_TRUE(got.hit && want.hit) << i;
    EXPECT_NEAR(got.range_m, want.range_m, 1e-3) << i;
    ++n;
  }
  EXPECT_EQ(n, 7);
}

TEST(DetailScene, TheCoarseSurfaceUnderTheRingsCastsNoShadow) {
  World w = MakeScenes(5.0, 30.0);
  DetailScene scene(*w.terrain, *w.outer);
  ASSERT_TRUE(scene.Prepare({5.0 * kDeg, 30.0 * kDeg, 150.0, 1.0}));
  const EmbreeScene rings(*w.terrain, scene.layers());
  // Points of the fine surface, shadow rays towards a sun 40 deg up in the
  // east: the composite agrees with the rings alone (the rays leave the
  // prism high above the ground), where the outer scene alone, whose surface
  // cuts through the fine one, would shadow many of them.
  const Eigen::Vector3d to_sun_L(std::cos(40 * kDeg), 0.0, std::sin(40 * kDeg));
  const Eigen::Vector3d to_sun_M = w.L->R_ML() * to_sun_L;
  std::vector<Ray> shadow;
  for (int i = -20; i <= 20; ++i) {
    for (int j = -20; j <= 20; ++j) {
      const Eigen::Vector3d t(5.0 * i + 0.3, 5.0 * j + 0.7, 0.0);
      const RayHit h = rings.CastRay(RayFromL(*w.L, t + Eigen::Vector3d(0, 0, 300.0), t));
      ASSERT_TRUE(h.hit);
      Ray s;
      s.dir_M = to_sun_M;
      s.origin_M = h.p_MQ_M + 1e-3 * h.normal_M;
      s.max_range_m = 20000.0;
      shadow.push_back(s);
    }
  }
  std::vector<uint8_t> got(shadow.size()), want(shadow.size()), coarse(shadow.size());
  scene.CalcOccludedBatch(shadow, got);
  rings.CalcOccludedBatch(shadow, want);
  w.outer->CalcOccludedBatch(shadow, coarse);
  int agree = 0, coarse_agree = 0, lit = 0;
  for (size_t k = 0; k < shadow.size(); ++k) {
    agree += got[k] == want[k];
    coarse_agree += coarse[k] == want[k];
    lit += want[k] == 0;
  }
  EXPECT_GT(lit, 200);
  EXPECT_GE(agree, static_cast<int>(0.99 * shadow.size()));
  EXPECT_LT(coarse_agree, agree);
}

TEST(DetailScene, PrepareKeepsTheRingsWhileTheyServeTheViewAndRebuildsOtherwise) {
  World w = MakeScenes(5.0, 30.0);
  DetailScene scene(*w.terrain, *w.outer);
  const Ellipsoid& e = Ellipsoid::Moon();
  auto view_at = [&](double east, double half, double spacing) {
    const Geodetic g = w.L->GeodeticOfL(Eigen::Vector3d(east, 0.0, 0.0));
    (void)e;
    return DetailView{g.lat_rad, g.lon_rad, half, spacing};
  };
  EXPECT_TRUE(scene.Prepare(view_at(0.0, 100.0, 1.0)));
  EXPECT_FALSE(scene.Prepare(view_at(0.0, 100.0, 1.0)));   // the same view
  EXPECT_FALSE(scene.Prepare(view_at(10.0, 100.0, 1.6)));  // a little further, coarser
  EXPECT_TRUE(scene.Prepare(view_at(10.0, 100.0, 0.6)));   // finer posts needed
  EXPECT_TRUE(scene.Prepare(view_at(10.0, 100.0, 2.0)));   // rings > 2x too fine
  EXPECT_TRUE(scene.Prepare(view_at(400.0, 100.0, 2.0)));  // footprint left the rings
  EXPECT_FALSE(scene.Prepare({kPi, 0.0, 100.0, 0.0}));     // no spacing: ignored
  EXPECT_EQ(scene.stats().builds, 4);
  EXPECT_EQ(scene.stats().reuses, 2);
  EXPECT_DOUBLE_EQ(scene.stats().spacing_m, 2.0);
  // A footprint that needs more posts than a ring may hold is coarsened.
  DetailSceneConfig small = TwoRings();
  small.max_posts_per_ring = 10'000;
  DetailScene capped(*w.terrain, *w.outer, small);
  EXPECT_TRUE(capped.Prepare(view_at(0.0, 500.0, 0.1)));
  EXPECT_EQ(capped.stats().coarsened, 1);
  EXPECT_LE(capped.stats().posts, 2 * 10'000);
  EXPECT_GT(capped.stats().spacing_m, 10.0);
}

TEST(DetailScene, OuterRingsAreKeptWhileTheyCoverTheMovingFootprint) {
  World w = MakeScenes(5.0, 30.0);
  DetailScene scene(*w.terrain, *w.outer);
  auto view_at = [&](double east, double half, double spacing) {
    const Geodetic g = w.L->GeodeticOfL(Eigen::Vector3d(east, 0.0, 0.0));
    return DetailView{g.lat_rad, g.lon_rad, half, spacing};
  };
  // Ring 0 115 m, ring 1 920 m and ring 2 7.4 km half wide.
  ASSERT_TRUE(scene.Prepare(view_at(0.0, 100.0, 1.0)));
  EXPECT_EQ(scene.stats().outer_builds, 2);
  const int64_t posts_first = scene.stats().posts_built;
  // 60 m on and a little finer: ring 0 is rebuilt, both outer rings serve.
  ASSERT_TRUE(scene.Prepare(view_at(60.0, 95.0, 0.9)));
  EXPECT_EQ(scene.stats().outer_builds, 2);
  EXPECT_EQ(scene.stats().outer_reuses, 2);
  EXPECT_LT(scene.stats().posts_built - posts_first, posts_first / 2);  // ring 0 only
  // 700 m on: ring 1 no longer covers half its width about the footprint.
  ASSERT_TRUE(scene.Prepare(view_at(700.0, 95.0, 0.9)));
  EXPECT_EQ(scene.stats().outer_builds, 3);
  EXPECT_EQ(scene.stats().outer_reuses, 3);
  // Posts more than 2x finer: every ring is rebuilt.
  ASSERT_TRUE(scene.Prepare(view_at(700.0, 95.0, 0.4)));
  EXPECT_EQ(scene.stats().outer_builds, 5);
  EXPECT_EQ(scene.stats().builds, 4);
  // A scene kept across moves sees what a fresh one sees: the same ring 0
  // under the footprint, and the same shadows to within the outer rings'
  // coarser posts.
  ASSERT_TRUE(scene.Prepare(view_at(760.0, 95.0, 0.4)));
  DetailScene fresh(*w.terrain, *w.outer);
  ASSERT_TRUE(fresh.Prepare(view_at(760.0, 95.0, 0.4)));
  ASSERT_EQ(scene.stats().outer_reuses, 5);
  const Eigen::Vector3d to_sun_M =
      w.L->R_ML() * Eigen::Vector3d(std::cos(5 * kDeg), 0.0, std::sin(5 * kDeg));
  std::vector<Ray> shadow;
  for (int i = -15; i <= 15; ++i) {
    for (int j = -15; j <= 15; ++j) {
      const Eigen::Vector3d t(760.0 + 6.0 * i + 0.3, 6.0 * j + 0.7, 0.0);
      const Ray down = RayFromL(*w.L, t + Eigen::Vector3d(1.0, 2.0, 300.0), t);
      const RayHit a = scene.CastRay(down), b = fresh.CastRay(down);
      ASSERT_TRUE(a.hit && b.hit);
      ASSERT_NEAR(a.range_m, b.range_m, 1e-3) << i << " " << j;
      Ray s;
      s.dir_M = to_sun_M;
      s.origin_M = b.p_MQ_M + 1e-3 * b.normal_M;
      s.max_range_m = 20000.0;
      shadow.push_back(s);
    }
  }
  std::vector<uint8_t> kept(shadow.size()), rebuilt(shadow.size());
  scene.CalcOccludedBatch(shadow, kept);
  fresh.CalcOccludedBatch(shadow, rebuilt);
  int agree = 0, shadowed = 0;
  for (size_t k = 0; k < shadow.size(); ++k) {
    agree += kept[k] == rebuilt[k];
    shadowed += rebuilt[k];
  }
  EXPECT_GT(shadowed, 50);  // a sun 5 deg up over rough ground
  EXPECT_GE(agree, static_cast<int>(0.98 * shadow.size()));
}

TEST(DetailScene, AViewNearThePoleGetsRingsThatStopShortOfIt) {
  World w = MakeScenes(-89.5, 45.0);
  DetailScene scene(*w.terrain, *w.outer);
  // 10 km from the pole, a 2 km footprint: ring 2 (64x wider) would cross
  // the pole and is clamped; rays there still hit (the rings, then the outer
  // scene).
  const Geodetic g = w.L->GeodeticOfL(Eigen::Vector3d(0.0, -10000.0, 0.0));
  ASSERT_LT(g.lat_rad, -89.8 * kDeg);
  ASSERT_TRUE(scene.Prepare({g.lat_rad, g.lon_rad, 1000.0, 4.0}));
  EXPECT_EQ(scene.stats().coarsened, 0);
  for (const SceneLayer& l : scene.layers()) {
    EXPECT_GT(l.grid.lat_of_row(l.grid.rows - 1), -kPi / 2) << l.name;
    EXPECT_LT(l.grid.lat_of_row(0), kPi / 2) << l.name;
  }
  int hits = 0;
  for (int i = -4; i <= 4; ++i) {
    const Eigen::Vector3d t(500.0 * i, -10000.0 + 400.0 * i, 0.0);
    hits += scene.CastRay(RayFromL(*w.L, t + Eigen::Vector3d(0, 0, 3000.0), t)).hit;
  }
  EXPECT_EQ(hits, 9);
}

TEST(RayMarchLevels, MeetTheSameSurfaceAsTheFullMarch) {
  const auto terrain = MakeWorld(5.0, 30.0);
  const LandingFrame L(5.0 * kDeg, 30.0 * kDeg);
  const TerrainRayMarcher full(*terrain);
  RayMarchConfig lod;
  lod.lod_fraction = 0.02;
  const TerrainRayMarcher levels(*terrain, lod);
  RayMarchConfig beam = lod;
  beam.footprint_rad = 1e-3;
  const TerrainRayMarcher footprint(*terrain, beam);
  double max_diff = 0.0, sum_fp = 0.0, sum2_fp = 0.0;
  int n = 0;
  for (int i = 0; i < 40; ++i) {
    // From 2 km, nadir and 30 deg off it.
    const Eigen::Vector3d from(37.0 * i - 700.0, 11.0 * i - 200.0, 2000.0);
    const Eigen::Vector3d to = from + Eigen::Vector3d(i % 2 ? 0.0 : 1150.0, 0.0, -2000.0);
    const Ray r = RayFromL(L, from, to);
    const RayHit a = full.CastRay(r), b = levels.CastRay(r), c = footprint.CastRay(r);
    ASSERT_TRUE(a.hit && b.hit && c.hit) << i;
    max_diff = std::max(max_diff, std::abs(a.range_m - b.range_m));
    const double d = c.range_m - a.range_m;
    sum_fp += d;
    sum2_fp += d * d;
    ++n;
  }
  // Levels only while marching: the crossing is the full surface's.
  EXPECT_LT(max_diff, 2e-3);
  // On the beam's footprint (2 m posts from 2 km): the detail under 2 m is
  // left out, a few centimetres RMS of the 0.5 m fBm, zero on average.
  const double rms = std::sqrt(sum2_fp / n);
  EXPECT_GT(rms, 1e-4);
  EXPECT_LT(rms, 0.5);
  EXPECT_LT(std::abs(sum_fp / n), 0.2);
}

}  // namespace
}  // namespace trnsim

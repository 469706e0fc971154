// Over a world every sensor sees the same surface (sim/frame_terrain.h): the
// same rays cast through the camera's and the flash LIDAR's frame scenes and
// through the beams' march (altimeter, velocimeter, NDL, laser altimeter)
// give the same ranges at the posts' resolution; without a world, frames cast
// on the run's caster itself.

#include "sim/frame_terrain.h"

#include <gtest/gtest.h>

#include <algorithm>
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

TEST(FrameTerrain, CameraLidarAndBeamsSeeTheSameSurface) {
  WorldDetailConfig c;
  c.site_lat_rad = -20.0 * kDeg;
  c.site_lon_rad = 100.0 * kDeg;
  c.size_east_m = 8000.0;
  c.size_north_m = 8000.0;
  c.finest_m = 0.1;
  c.seed = 5;
  c.craters.d_max_m = 60.0;
  c.rocks.d_max_m = 1.5;
  c.roughness.reference_scale_m = 60.0;
  c.roughness.rms_m = 0.3;
  c.cache_mb = 128;
  TerrainStack terrain;
  terrain.AddLayer(std::make_unique<WorldDetailTerrain>(c), {BlendMode::kAdd, 500.0});
  const LandingFrame L(c.site_lat_rad, c.site_lon_rad);
  // The run's pieces (sim/run.cpp): the scene at coarse posts, the beams'
  // march with levels of detail and a 1 mrad footprint.
  const EmbreeScene scene(terrain, PlanSceneLayers(terrain, L, {}, 1.0, 200'000));
  RayMarchConfig rc;
  rc.lod_fraction = 0.02;
  rc.footprint_rad = 1e-3;
  const TerrainRayMarcher beams(terrain, rc);
  ModelContext ctx;
  ctx.terrain = &terrain;
  ctx.ray_caster = &beams;
  ctx.frame_scene = &scene;

  // A nadir sensor 120 m above the site; boresight +z of S down.
  const Eigen::Vector3d p_MS_M = L.ToM(Eigen::Vector3d(0.0, 0.0, 120.0));
  Eigen::Matrix3d R_LS;
  R_LS << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d R_MS = L.R_ML() * R_LS;
  FrameTerrain camera, lidar;
  const RayCaster& cam = camera.Prepare(ctx, R_MS, p_MS_M, 30 * kDeg, 30 * kDeg, 512, 512);
  const RayCaster& lid = lidar.Prepare(ctx, R_MS, p_MS_M, 20 * kDeg, 20 * kDeg, 128, 128);
  ASSERT_NE(camera.scene(), nullptr);
  ASSERT_NE(lidar.scene(), nullptr);
  // Each frame got posts at half its GSD (the camera's 0.12 m GSD hits the
  // world's finest 0.1 m; the LIDAR's 0.33 m gives ~0.17 m).
  EXPECT_DOUBLE_EQ(camera.scene()->stats().spacing_m, 0.1);
  EXPECT_NEAR(lidar.scene()->stats().spacing_m, 0.5 * 120.0 * 2 * std::tan(10 * kDeg) / 128, 0.02);
  // The same rays (a grid over the LIDAR's footprint) through each path.
  double d_cam = 0.0, d_lid = 0.0, relief_lo = 1e9, relief_hi = -1e9;
  int n = 0;
  for (int i = -7; i <= 7; ++i) {
    for (int j = -7; j <= 7; ++j) {
      Ray r;
      r.origin_M = p_MS_M;
      r.dir_M = (R_MS * Eigen::Vector3d(0.02 * i, 0.02 * j, 1.0)).normalized();
      const RayHit a = beams.CastRay(r), b = cam.CastRay(r), k = lid.CastRay(r);
      ASSERT_TRUE(a.hit && b.hit && k.hit) << i << " " << j;
      d_cam += (b.range_m - a.range_m) * (b.range_m - a.range_m);
      d_lid += (k.range_m - a.range_m) * (k.range_m - a.range_m);
      relief_lo = std::min(relief_lo, a.range_m * r.dir_M.dot(R_MS.col(2)));
      relief_hi = std::max(relief_hi, a.range_m * r.dir_M.dot(R_MS.col(2)));
      ++n;
    }
  }
  const double rms_cam = std::sqrt(d_cam / n), rms_lid = std::sqrt(d_lid / n);
  // The surface has relief (craters, rocks) far beyond the differences...
  EXPECT_GT(relief_hi - relief_lo, 0.5);
  // ...which stay far within the posts' resolution: 0.1 m (camera) and
  // 0.17 m (LIDAR) posts against the beams' 0.12 m footprint (measured
  // 0.3 mm and 5 mm RMS).
  RecordProperty("rms_camera_m", std::to_string(rms_cam));
  RecordProperty("rms_lidar_m", std::to_string(rms_lid));
  EXPECT_LT(rms_cam, 0.02) << rms_cam;
  EXPECT_LT(rms_lid, 0.05) << rms_lid;
  EXPECT_GT(rms_lid, 0.0);

  // The world's albedo under the camera's ring 0, about the normal albedo.
  AlbedoMap map;
  ASSERT_TRUE(camera.UpdateAlbedo(terrain, L, 0.12, &map));
  map.Validate();
  EXPECT_GE((map.cols - 1) * map.spacing_m, 2.0 * camera.scene()->ring0().half_width_m - 1e-6);
  double sum = 0.0, lo = 1.0, hi = 0.0;
  for (float v : map.values) {
    sum += v;
    lo = std::min(lo, static_cast<double>(v));
    hi = std::max(hi, static_cast<double>(v));
  }
  EXPECT_NEAR(sum / map.values.size(), 0.12, 0.03);
  EXPECT_GE(lo, 0.7 * 0.12 - 1e-6);
  EXPECT_LE(hi, 1.3 * 0.12 + 1e-6);
  EXPECT_GT(hi - lo, 0.01);
  const std::vector<float> before = map.values;
  ASSERT_TRUE(camera.UpdateAlbedo(terrain, L, 0.12, &map));  // no rebuild: kept
  EXPECT_EQ(map.values, before);
  TerrainStack bare;
  EXPECT_FALSE(FillWorldAlbedo(bare, L, L.lat_rad(), L.lon_rad(), 50.0, 1.0, 0.12, &map));

  // Without a world (no frame scene) a frame casts on the run's caster.
  ModelContext plain = ctx;
  plain.frame_scene = nullptr;
  FrameTerrain other;
  EXPECT_EQ(&other.Prepare(plain, R_MS, p_MS_M, 0.5, 0.5, 64, 64), &beams);
  EXPECT_EQ(other.scene(), nullptr);
}

}  // namespace
}  // namespace trnsim

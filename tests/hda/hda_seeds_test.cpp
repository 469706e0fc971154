// The HDA against truth over seeds of procedural terrain: Golombek-Rapp rocks
// (k = 0.1) and equilibrium craters at 0.1 m posts, 130 m square; the hazard
// LIDAR (data/sensors/hazard_lidar.yaml) on its 3 x 3 gimbal scan from 1 km
// slant range (Embree ray casting, range noise and dropouts); the map and
// site of the robotic lander (4 m footprint, 0.30 m / 10 deg). Per seed the
// per-cell false-negative rate for hazards (>= 0.30 m relief or > 10 deg)
// and whether the chosen site is truly safe are scored against the terrain.
// TRNSIM_HDA_SEEDS (default 3) sets the number of seeds,
// TRNSIM_HDA_FIRST_SEED the first (default 1) and TRNSIM_HDA_FOOTPRINT_M the
// footprint; with a seed count the test prints one
// line per seed and the totals (docs/performance.md).

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "env/procedural.h"
#include "hda/hda.h"
#include "render/embree_scene.h"
#include "sensors/flash_lidar.h"
#include "sensors/lidar_gimbal.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

struct SeedOutcome {
  HdaResult result;
  HdaTruthScore score;
};

SeedOutcome RunSeed(uint64_t seed, const HdaVehicleConfig& vehicle) {
  ProceduralTerrainConfig tc;
  tc.site_lat_rad = 0.0;
  tc.site_lon_rad = 23.5 * kDegToRad;
  tc.size_east_m = tc.size_north_m = 130.0;
  tc.resolution_m = 0.1;
  tc.seed = seed;
  tc.craters.d_min_m = 0.5;
  tc.craters.d_max_m = 60.0;
  tc.rocks.k = 0.1;
  tc.rocks.d_min_m = 0.2;
  tc.rocks.d_max_m = 3.0;
  tc.roughness.rms_m = 0.1;
  tc.roughness.reference_scale_m = 50.0;
  const std::unique_ptr<RasterTerrain> terrain = MakeProceduralTerrainSource(tc);
  const LandingFrame L(tc.site_lat_rad, tc.site_lon_rad);
  const EmbreeScene scene(*terrain, PlanSceneLayers(*terrain, L, {}));
  const FlashLidarConfig lc =
      LoadFlashLidarConfigFile(testing::SourceDir() / "data/sensors/hazard_lidar.yaml");
  FlashLidar lidar(lc, RngStreams(seed, 0).Stream(lc.name));
  const GimbalConfig gimbal;
  const Eigen::Vector3d p_M = L.ToM({-600, 0, 800});
  std::vector<HdaFrame> frames;
  for (int k = 0; k < gimbal.points(); ++k) {
    const Eigen::Vector2d a = CalcGimbalAim(gimbal, k);
    const double h = terrain->CalcHeightBelow(L, {a.x(), a.y(), 0.0});
    const FlashLidarFrame f =
        lidar.CalcFrameAt(CalcAimedX_MS(p_M, L.ToM({a.x(), a.y(), std::isfinite(h) ? h : 0.0}), L),
                          SimTime::FromSeconds(0.1 * k), scene);
    HdaFrame hf;
    hf.points_M = f.points_M;
    hf.X_MS = f.X_MS;
    frames.push_back(std::move(hf));
  }
  HdaConfig c;
  c.vehicle = vehicle;
  c.max_region_size_m = 100.0;
  SeedOutcome o;
  o.result = CalcHazardMap(frames, L, c);
  o.score = ScoreAgainstTruth(o.result, SampleElevationGrid(*terrain, L, o.result.elevation), c);
  return o;
}

TEST(HdaSeeds, FalseNegativesAndSiteSafetyOnRockyProceduralTerrain) {
  const char* env = std::getenv("TRNSIM_HDA_SEEDS");
  const int seeds = env ? std::atoi(env) : 3;
  // TRNSIM_HDA_FIRST_SEED: the first seed (default 1), to split a long loop.
  const char* first_env = std::getenv("TRNSIM_HDA_FIRST_SEED");
  const int first = first_env ? std::atoi(first_env) : 1;
  HdaVehicleConfig robotic;
  robotic.footprint_diameter_m = 4.0;
  // TRNSIM_HDA_FOOTPRINT_M: another footprint diameter (12 for the LSAM).
  if (const char* d = std::getenv("TRNSIM_HDA_FOOTPRINT_M"))
    robotic.footprint_diameter_m = std::atof(d);
  int64_t fn = 0, pos = 0;
  int ok = 0, safe = 0;
  double worst_fn_rate = 0.0;
  for (int s = first; s < first + seeds; ++s) {
    const SeedOutcome o = RunSeed(static_cast<uint64_t>(s), robotic);
    fn += o.score.false_negative;
    pos += o.score.false_negative + o.score.true_positive;
    worst_fn_rate = std::max(worst_fn_rate, o.score.false_negative_rate);
    ok += o.result.ok() ? 1 : 0;
    safe += o.score.site_truly_safe ? 1 : 0;
    if (env) {
      std::printf(
          "seed %d: %s, hazard fraction %.3f, FN rate %.5f (%lld / %lld), FP rate %.4f, site %s\n",
          s, HdaStatusToString(o.result.status).c_str(), o.result.hazard_fraction,
          o.score.false_negative_rate, static_cast<long long>(o.score.false_negative),
          static_cast<long long>(o.score.false_negative + o.score.true_positive),
          o.score.false_positive_rate,
          o.result.ok() ? (o.score.site_truly_safe ? "truly safe" : "NOT SAFE") : "-");
      std::fflush(stdout);
    }
    // Never a site claimed safe on a hazard.
    if (o.result.ok()) {
      EXPECT_TRUE(o.score.site_truly_safe) << "seed " << s;
    }
  }
  const double pooled = pos > 0 ? static_cast<double>(fn) / static_cast<double>(pos) : 0.0;
  std::printf("%d seeds: %d ok, %d truly safe; pooled FN rate %.5f (%lld / %lld), worst %.5f\n",
              seeds, ok, safe, pooled, static_cast<long long>(fn), static_cast<long long>(pos),
              worst_fn_rate);
  EXPECT_LE(pooled, 0.01);
  EXPECT_GT(pos, 1000 * seeds);  // the terrain has hazards to find
}

}  // namespace
}  // namespace trnsim

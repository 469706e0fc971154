// The camera as a scheduled model: built from a scenario's sensors mapping,
// ticked with truth states, its frames written as they are taken.

#include "sim/camera_model.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "core/output.h"
#include "render/embree_scene.h"
#include "tests/render/camera_test_terrains.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

TEST(CameraModel, TakesFramesInItsPhasesAndWritesThem) {
  const auto dir = testing::MakeTempDir("camera_model");
  WriteFileAtomically(dir / "cam.yaml",
                      "width: 48\nheight: 40\nfov_deg: 40\nbits: 8\nrate_hz: 2\n"
                      "mesh: {half_width_m: 300, tile_quads: 16}\n");
  const ConfigNode root = ConfigNode::LoadString(
      "sensors:\n  cam: {type: camera, camera: cam.yaml, phases: [approach], max_height_m: 500,"
      " sun_azimuth_deg: 270, sun_elevation_deg: 10}\n",
      "scenario.yaml", dir);
  ScheduledModelRegistry registry;
  RegisterCameraModel(&registry);
  const RngStreams streams(5, 0);
  ModelBuildContext build;
  build.streams = &streams;
  build.out_dir = dir;
  auto models = registry.MakeModels(root.Child("sensors"), build);
  ASSERT_EQ(models.size(), 1u);
  ScheduledModel& m = *models[0];
  EXPECT_EQ(m.period(), SimTime::FromSeconds(0.5));
  EXPECT_TRUE(m.RunsInPhase(FlightPhase::kApproach));
  EXPECT_FALSE(m.RunsInPhase(FlightPhase::kBraking));

  const LandingFrame L(0.0, 0.0);
  testing::LocalFunctionTerrain crater(
      L, [](double x, double y) { return testing::ParaboloidCrater(x, y, 60.0, 12.0); }, 500.0, 2.0,
      "crater");
  ModelContext ctx;
  ctx.phase = FlightPhase::kApproach;
  ctx.terrain = &crater;
  ctx.landing_frame = &L;
  KinematicState truth;
  std::vector<size_t> published;
  for (double h : {300.0, 250.0, 900.0}) {  // the last is above max_height_m: no frame
    truth.p_MB_M = L.ToM(Eigen::Vector3d(5.0, -3.0, h));
    const std::vector<Measurement> ms = m.Update(SimTime::FromSeconds(h), truth, {}, ctx);
    published.push_back(ms.size());
    if (!ms.empty()) {
      // The frame is written as it is taken (streaming), and published.
      const auto& f = std::get<FrameMeasurement>(ms[0]);
      EXPECT_EQ(f.sensor, "cam");
      EXPECT_EQ(f.t, SimTime::FromSeconds(h));
      EXPECT_TRUE(f.valid);
      EXPECT_TRUE(std::filesystem::exists(dir / f.product)) << f.product;
    }
  }
  EXPECT_EQ(published, (std::vector<size_t>{1, 1, 0}));
  EXPECT_EQ(m.samples(), 2);
  // The index is committed at the end only.
  EXPECT_FALSE(std::filesystem::exists(dir / "sensors" / "cam.csv"));
  m.Finish();
  EXPECT_TRUE(std::filesystem::exists(dir / "images" / "cam_000000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "images" / "cam_000001_depth.tif"));
  const auto j = nlohmann::json::parse(ReadTextFile(dir / "images" / "cam_000001.json"));
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_NEAR(j["sun"]["elevation_deg_L"].get<double>(), 10.0, 0.05);
  EXPECT_GT(j["lit_pixels"].get<int>(), 0);
  EXPECT_LT(j["lit_pixels"].get<int>(), 48 * 40);  // the bowl is partly in shadow
  const std::string index = ReadTextFile(dir / "sensors" / "cam.csv");
  EXPECT_NE(index.find("cam_000001.png"), std::string::npos) << index;
}

TEST(CameraModel, RayCastRendererUsesTheRunsRayCaster) {
  const auto dir = testing::MakeTempDir("camera_model_raycast");
  WriteFileAtomically(dir / "cam.yaml",
                      "width: 48\nheight: 40\nfov_deg: 40\nbits: 8\nrate_hz: 2\n"
                      "renderer: raycast\nraycast: {samples_per_pixel: 4, threads: 2}\n");
  const ConfigNode root = ConfigNode::LoadString(
      "sensors:\n  cam: {type: camera, camera: cam.yaml, phases: [approach], max_height_m: 500,"
      " sun_azimuth_deg: 270, sun_elevation_deg: 10}\n",
      "scenario.yaml", dir);
  ScheduledModelRegistry registry;
  RegisterCameraModel(&registry);
  const RngStreams streams(5, 0);
  ModelBuildContext build;
  build.streams = &streams;
  build.out_dir = dir;
  auto models = registry.MakeModels(root.Child("sensors"), build);
  ASSERT_EQ(models.size(), 1u);
  ScheduledModel& m = *models[0];
  const LandingFrame L(0.0, 0.0);
  testing::LocalFunctionTerrain crater(
      L, [](double x, double y) { return testing::ParaboloidCrater(x, y, 60.0, 12.0); }, 500.0, 2.0,
      "crater");
  const EmbreeScene scene(crater, PlanSceneLayers(crater, L, {}));
  ModelContext ctx;
  ctx.phase = FlightPhase::kApproach;
  ctx.terrain = &crater;
  ctx.landing_frame = &L;
  KinematicState truth;
  truth.p_MB_M = L.ToM(Eigen::Vector3d(5.0, -3.0, 300.0));
  // Without the run's ray caster the raycast backend cannot render.
  EXPECT_THROW(m.Update(SimTime::FromSeconds(1.0), truth, {}, ctx), ConfigError);
  ctx.ray_caster = &scene;
  for (double h : {300.0, 250.0}) {
    truth.p_MB_M = L.ToM(Eigen::Vector3d(5.0, -3.0, h));
    EXPECT_EQ(m.Update(SimTime::FromSeconds(h), truth, {}, ctx).size(), 1u);
  }
  EXPECT_EQ(m.samples(), 2);
  m.Finish();
  const auto j = nlohmann::json::parse(ReadTextFile(dir / "images" / "cam_000001.json"));
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_EQ(j["renderer_backend"], "raycast");
  EXPECT_NE(j["renderer_reason"].get<std::string>().find("renderer: raycast"), std::string::npos);
  EXPECT_GT(j["lit_pixels"].get<int>(), 0);
  EXPECT_LT(j["lit_pixels"].get<int>(), 48 * 40);  // the bowl is partly in shadow
  EXPECT_TRUE(std::filesystem::exists(dir / "images" / "cam_000001.png"));
}

TEST(CameraModel, BadBlockIsAConfigError) {
  const auto dir = testing::MakeTempDir("camera_model_bad");
  WriteFileAtomically(dir / "cam.yaml", "width: 48\n");
  ScheduledModelRegistry registry;
  RegisterCameraModel(&registry);
  const RngStreams streams(5, 0);
  ModelBuildContext build;
  build.streams = &streams;
  for (const char* block : {"{type: camera}", "{type: camera, camera: cam.yaml, phases: [cruise]}",
                            "{type: camera, camera: cam.yaml, max_heigth_m: 5}"}) {
    const ConfigNode root = ConfigNode::LoadString(std::string("sensors:\n  cam: ") + block + "\n",
                                                   "scenario.yaml", dir);
    EXPECT_THROW(registry.MakeModels(root.Child("sensors"), build), ConfigError) << block;
  }
}

}  // namespace
}  // namespace trnsim

// EGL is a configure-time option (TRNSIM_WITH_EGL, found or not): the library
// reports what was configured, and the ray-cast camera works either way. CI
// configures a second tree with -DTRNSIM_WITH_EGL=OFF and runs this test there.

#include <gtest/gtest.h>

#include <string>

#include "core/errors.h"
#include "core/rng.h"
#include "render/gl_renderer.h"
#include "render/ray_march.h"
#include "sensors/camera.h"
#include "tests/render/camera_test_terrains.h"

namespace trnsim {
namespace {

const LandingFrame& Site() {
  static const LandingFrame L(10.0 * kDegToRad, 20.0 * kDegToRad);
  return L;
}

TEST(EglOption, RendererAvailabilityIsTheConfiguredOne) {
  // TRNSIM_EXPECT_EGL is what CMake decided (TRNSIM_WITH_EGL and EGL found).
  EXPECT_EQ(HasEglRenderer(), TRNSIM_EXPECT_EGL != 0);
}

TEST(EglOption, WithoutEglTheFactoryNamesTheMissingBackend) {
  if (HasEglRenderer()) GTEST_SKIP() << "built with EGL";
  try {
    (void)DescribeEglContext();
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("built without EGL"), std::string::npos) << e.what();
  }
}

TEST(EglOption, RayCastCameraRendersWithOrWithoutEgl) {
  const testing::LocalFunctionTerrain hills(Site(), testing::SmoothHills, 600.0, 1.0, "hills");
  const TerrainRayMarcher caster(hills);
  CameraConfig cfg = LoadCameraConfig(ConfigNode::LoadString(
      "width: 32\nheight: 24\nfov_deg: 40\nrenderer: raycast\nnoise: false\n", "camera.yaml"));
  const Camera camera(cfg, MakeCameraRenderer(cfg, hills, Site(), nullptr, &caster), hills, Site());
  const Pose X_MC = Site().X_ML() * MakeViewPoseInL({0.0, 0.0, 300.0}, 0, 0, 0);
  const Eigen::Vector3d to_sun_M = Site().R_ML() * Eigen::Vector3d(0.6, 0.0, 0.8);
  Rng rng = RngStreams(1, 0).Stream("camera");
  const CameraFrame f = camera.CalcFrame(X_MC, to_sun_M, SimTime(), &rng);
  EXPECT_TRUE(f.valid) << f.flag;
  EXPECT_EQ(f.valid_pixels, 32 * 24);
  EXPECT_GT(f.lit_pixels, 0);
}

}  // namespace
}  // namespace trnsim

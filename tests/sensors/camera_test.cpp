#include "sensors/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "core/output.h"
#include "render/ray_march.h"
#include "tests/render/camera_test_terrains.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

const LandingFrame& Site() {
  static const LandingFrame L(-5.0 * kDegToRad, 30.0 * kDegToRad);
  return L;
}

Eigen::Vector3d SunInM(double az_deg, double el_deg) {
  const double az = az_deg * kDegToRad, el = el_deg * kDegToRad;
  return Site().R_ML() *
         Eigen::Vector3d(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
}

Pose NadirPose(double x, double y, double z) {
  return Site().X_ML() * MakeViewPoseInL({x, y, z}, 0, 0, 0);
}

CameraConfig ParseCamera(const std::string& yaml) {
  return LoadCameraConfig(ConfigNode::LoadString(yaml, "camera.yaml"));
}

// A renderer double: radiance = a + b * (u - cx) of the ideal view, depth 100 m.
class RampRenderer final : public SceneRenderer {
 public:
  RampRenderer(double a, double b, bool black = false) : a_(a), b_(b), black_(black) {}
  RenderedImage Render(const RenderView& v, const RenderLighting&) override {
    RenderedImage img;
    img.width = v.width;
    img.height = v.height;
    const size_t n = static_cast<size_t>(v.width) * v.height;
    img.radiance.resize(n);
    img.visibility.assign(n, black_ ? 0.0f : 1.0f);
    img.depth_m.assign(n, 100.0f);
    for (int r = 0; r < v.height; ++r) {
      for (int c = 0; c < v.width; ++c) {
        img.radiance[static_cast<size_t>(r) * v.width + c] =
            black_ ? 0.0f : static_cast<float>(a_ + b_ * (c - v.cx));
      }
    }
    return img;
  }
  std::string description() const override { return "ramp double"; }

 private:
  double a_, b_;
  bool black_;
};

const testing::LocalFunctionTerrain& Plane() {
  static const testing::LocalFunctionTerrain t(
      Site(), [](double, double) { return 0.0; }, 1000.0, 1.0, "plane");
  return t;
}

TEST(CameraConfig, LoadsTheShippedNavCamera) {
  const CameraConfig c =
      LoadCameraConfigFile(testing::SourceDir() / "data/sensors/nav_camera.yaml");
  EXPECT_EQ(c.name, "nav_camera");
  EXPECT_EQ(c.width, 512);
  EXPECT_EQ(c.bits, 12);
  EXPECT_NEAR(c.fov_rad, 30.0 * kDegToRad, 1e-15);
  EXPECT_EQ(c.photometry.model, PhotometricModel::kLunarLambert);
  EXPECT_EQ(c.backend, CameraBackend::kAuto);
  EXPECT_EQ(c.raycast.samples_per_pixel, 1);
  const CameraIntrinsics k = CalcIntrinsics(c);
  EXPECT_NEAR(k.fx, 256.0 / std::tan(15.0 * kDegToRad), 1e-9);
  EXPECT_NEAR(k.cx, 255.5, 1e-12);
}

TEST(CameraConfig, BadInputIsAClearError) {
  try {
    ParseCamera("width: 64\nwidht: 64\n");
    FAIL() << "unknown key accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("widht"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseCamera("fov_deg: 0\n"), ConfigError);
  EXPECT_THROW(ParseCamera("bits: 10\n"), ConfigError);
  EXPECT_THROW(ParseCamera("fx: 100\n"), ConfigError);  // needs fy, cx, cy too
  EXPECT_THROW(ParseCamera("photometry: {model: phong}\n"), ConfigError);
  EXPECT_THROW(ParseCamera("exposure: {time_s: 0.01, gain: 2}\n"), ConfigError);
  for (const char* bad : {"renderer: vulkan\n", "raycast: {samples_per_pixel: 3}\n",
                          "raycast: {samples_per_pixel: 0}\n", "raycast: {threads: -2}\n",
                          "raycast: {sample_per_pixel: 4}\n"}) {
    try {
      ParseCamera(bad);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), "camera.yaml") << bad;
      EXPECT_GT(e.line(), 0) << bad;
      const bool names_key = e.key().find("renderer") != std::string::npos ||
                             e.key().find("raycast") != std::string::npos;
      EXPECT_TRUE(names_key) << e.what();
    }
  }
  const CameraConfig c = ParseCamera("fx: 100\nfy: 110\ncx: 31.5\ncy: 30\nwidth: 64\nheight: 60\n");
  EXPECT_EQ(CalcIntrinsics(c).fy, 110.0);
}

TEST(CameraConfig, RendererKeysRoundTrip) {
  for (CameraBackend b : {CameraBackend::kEgl, CameraBackend::kRayCast, CameraBackend::kAuto}) {
    EXPECT_EQ(StringToCameraBackend(CameraBackendToString(b)), b);
  }
  EXPECT_THROW(StringToCameraBackend("gl"), ConfigError);
  const CameraConfig c =
      ParseCamera("renderer: raycast\nraycast: {samples_per_pixel: 9, threads: 1}\n");
  EXPECT_EQ(c.backend, CameraBackend::kRayCast);
  EXPECT_EQ(c.raycast.samples_per_pixel, 9);
  EXPECT_EQ(c.raycast.threads, 1);
}

TEST(CameraBackendChoice, AutoTakesRayCastOnSoftwareEglAndEglOnHardware) {
  EXPECT_TRUE(IsSoftwareGlRenderer(
      "EGL surfaceless: llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6"));
  EXPECT_TRUE(IsSoftwareGlRenderer("EGL device: Softpipe, OpenGL 3.3"));
  EXPECT_FALSE(IsSoftwareGlRenderer("EGL device: NVIDIA H100 PCIe/PCIe/SSE2, OpenGL 4.6.0"));
  CameraBackendChoice c = ChooseAutoCameraBackend(true, "EGL surfaceless: llvmpipe (LLVM 15)");
  EXPECT_EQ(c.backend, CameraBackend::kRayCast);
  EXPECT_NE(c.reason.find("software"), std::string::npos) << c.reason;
  EXPECT_NE(c.reason.find("llvmpipe"), std::string::npos) << c.reason;
  c = ChooseAutoCameraBackend(true, "EGL device: NVIDIA H100 PCIe/PCIe/SSE2, OpenGL 4.6.0");
  EXPECT_EQ(c.backend, CameraBackend::kEgl);
  EXPECT_NE(c.reason.find("hardware"), std::string::npos) << c.reason;
  c = ChooseAutoCameraBackend(false, "no EGL display");
  EXPECT_EQ(c.backend, CameraBackend::kRayCast);
  EXPECT_NE(c.reason.find("no EGL display"), std::string::npos) << c.reason;
  // Explicit choices are taken as asked, and say so.
  CameraConfig cfg;
  cfg.backend = CameraBackend::kRayCast;
  c = ChooseCameraBackend(cfg);
  EXPECT_EQ(c.backend, CameraBackend::kRayCast);
  EXPECT_NE(c.reason.find("renderer: raycast"), std::string::npos) << c.reason;
  // auto on this machine: whatever EGL gives, the choice follows the rule.
  cfg.backend = CameraBackend::kAuto;
  c = ChooseCameraBackend(cfg);
  EXPECT_NE(c.backend, CameraBackend::kAuto);
  EXPECT_EQ(c.reason.rfind("auto: ", 0), 0u) << c.reason;
  EXPECT_EQ(c.backend == CameraBackend::kRayCast,
            !HasEglRenderer() || c.reason.find("hardware") == std::string::npos)
      << c.reason;
}

TEST(Camera, RayCastRendererNeedsACasterAndRecordsItsChoice) {
  CameraConfig c = ParseCamera("width: 32\nheight: 24\nfov_deg: 40\nrenderer: raycast\n");
  const CameraBackendChoice choice = ChooseCameraBackend(c);
  try {
    MakeCameraRenderer(c, choice, Plane(), Site(), nullptr, nullptr);
    FAIL() << "raycast without a caster accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "renderer");
  }
  const TerrainRayMarcher march(Plane());
  const Camera cam(c, MakeCameraRenderer(c, choice, Plane(), Site(), nullptr, &march), Plane(),
                   Site(), choice);
  const CameraFrame f = cam.CalcFrame(NadirPose(0, 0, 50), SunInM(90, 30), SimTime(), nullptr);
  EXPECT_TRUE(f.valid) << f.flag;
  EXPECT_EQ(f.lit_pixels, 32 * 24);
  const auto j = nlohmann::json::parse(cam.CalcSidecarJson(f));
  EXPECT_EQ(j["renderer_backend"], "raycast");
  EXPECT_EQ(j["renderer_reason"], choice.reason);
  EXPECT_EQ(j["raycast"]["samples_per_pixel"].get<int>(), 1);
  EXPECT_NE(j["renderer"].get<std::string>().find("ray cast"), std::string::npos);
}

TEST(Camera, BrownConradyRoundTrips) {
  BrownConrady d;
  d.k1 = -0.12;
  d.k2 = 0.03;
  d.k3 = -0.004;
  d.p1 = 1e-3;
  d.p2 = -2e-3;
  for (double x : {-0.4, -0.1, 0.0, 0.2, 0.35}) {
    for (double y : {-0.3, 0.0, 0.25}) {
      const Eigen::Vector2d p(x, y);
      EXPECT_TRUE(testing::CompareMatrices(d.Undistort(d.Distort(p)), p, 1e-12));
    }
  }
  // Barrel distortion pulls points toward the centre.
  EXPECT_LT(d.Distort(Eigen::Vector2d(0.3, 0.0)).x(), 0.3);
}

CameraConfig ExactDetector() {
  CameraConfig c;
  c.width = 48;
  c.height = 40;
  c.fov_rad = 40 * kDegToRad;
  c.bits = 16;
  c.noise = false;
  c.psf_sigma_px = 0.0;
  c.exposure.full_well_e = 65535.0;  // gain 1 e-/DN
  c.exposure.black_level_dn = 0.0;
  c.exposure.dark_current_e_per_s = 0.0;
  c.exposure.time_s = 1.0;
  c.exposure.signal_e_per_s_at_unit_if = 1e4;
  return c;
}

TEST(Camera, DistortedFrameSamplesTheUndistortedRay) {
  CameraConfig c = ExactDetector();
  c.distortion.k1 = -0.15;
  c.distortion.p1 = 0.002;
  Camera cam(c, std::make_unique<RampRenderer>(0.5, 1e-3), Plane(), Site());
  const CameraFrame f = cam.CalcFrame(NadirPose(0, 0, 100), SunInM(0, 45), SimTime(), nullptr);
  ASSERT_TRUE(f.valid) << f.flag;
  const CameraIntrinsics& k = cam.intrinsics();
  double worst = 0.0;
  for (int v = 0; v < k.height; v += 3) {
    for (int u = 0; u < k.width; u += 3) {
      const Eigen::Vector2d xn =
          k.distortion.Undistort(Eigen::Vector2d((u - k.cx) / k.fx, (v - k.cy) / k.fy));
      const double expected = 1e4 * (0.5 + 1e-3 * k.fx * xn.x());
      worst =
          std::max(worst, std::abs(f.dn.pixels[static_cast<size_t>(v) * k.width + u] - expected));
    }
  }
  EXPECT_LE(worst, 0.51);  // rounding to DN only
  // A projected point lands where its ray was sampled.
  const Eigen::Vector2d px = k.Project(Eigen::Vector3d(0.2, -0.1, 1.0));
  const Eigen::Vector2d back =
      k.distortion.Undistort(Eigen::Vector2d((px.x() - k.cx) / k.fx, (px.y() - k.cy) / k.fy));
  EXPECT_TRUE(testing::CompareMatrices(back, Eigen::Vector2d(0.2, -0.1), 1e-10));
}

TEST(Camera, ExposureAndNoiseMatchTheirStatistics) {
  CameraConfig c;
  c.width = c.height = 64;
  c.psf_sigma_px = 0.7;
  c.bits = 12;
  Camera cam(c, std::make_unique<RampRenderer>(0.1, 0.0), Plane(), Site());
  Rng rng = RngStreams(7, 0).Stream("camera");
  const CameraFrame f = cam.CalcFrame(NadirPose(0, 0, 100), SunInM(0, 45), SimTime(), &rng);
  const CameraExposureConfig& e = c.exposure;
  const double gain = e.full_well_e / 4095.0;
  const double mean_e =
      0.1 * e.signal_e_per_s_at_unit_if * e.time_s + e.dark_current_e_per_s * e.time_s;
  const double mean_dn = mean_e / gain + e.black_level_dn;
  const double var_dn = (mean_e + e.read_noise_e * e.read_noise_e) / (gain * gain) + 1.0 / 12.0;
  double s = 0, s2 = 0;
  for (uint16_t d : f.dn.pixels) {
    s += d;
    s2 += static_cast<double>(d) * d;
  }
  const double n = f.dn.pixels.size();
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, mean_dn, 4.0 * std::sqrt(var_dn / n) + 0.05);
  EXPECT_NEAR(std::sqrt(var), std::sqrt(var_dn), 0.05 * std::sqrt(var_dn));
}

TEST(Camera, IdenticalSeedsGiveIdenticalFrames) {
  CameraConfig c;
  c.width = c.height = 64;
  c.mesh.half_width_m = 200.0;
  c.mesh.finest_spacing_m = 2.0;
  c.mesh.tile_quads = 32;
  testing::LocalFunctionTerrain hills(Site(), testing::SmoothHills, 400.0, 1.0, "hills");
  Camera cam(c, MakeCameraRenderer(c, hills, Site(), nullptr, nullptr), hills, Site());
  auto frame = [&](uint64_t seed) {
    Rng rng = RngStreams(seed, 3).Stream("camera");
    return cam.CalcFrame(NadirPose(10, 20, 400), SunInM(100, 25), SimTime::FromSeconds(12.5), &rng);
  };
  const CameraFrame a = frame(42), b = frame(42), d = frame(43);
  ASSERT_TRUE(a.valid) << a.flag;
  EXPECT_GT(a.lit_pixels, 64 * 64 / 2);
  EXPECT_EQ(a.dn.pixels, b.dn.pixels);
  EXPECT_NE(a.dn.pixels, d.dn.pixels);
  EXPECT_EQ(cam.CalcSidecarJson(a), cam.CalcSidecarJson(b));
}

TEST(Camera, NeverPassesABlackFrameOff) {
  CameraConfig c = ExactDetector();
  Camera black(c, std::make_unique<RampRenderer>(0.0, 0.0, /*black=*/true), Plane(), Site());
  const CameraFrame f = black.CalcFrame(NadirPose(0, 0, 100), SunInM(0, 30), SimTime(), nullptr);
  EXPECT_FALSE(f.valid);
  EXPECT_NE(f.flag.find("no lit pixel"), std::string::npos) << f.flag;
  // At night a dark frame is a valid result.
  const CameraFrame night =
      black.CalcFrame(NadirPose(0, 0, 100), SunInM(0, -10), SimTime(), nullptr);
  EXPECT_TRUE(night.valid) << night.flag;
  // Below the terrain: flagged, not rendered.
  Camera cam(c, std::make_unique<RampRenderer>(0.5, 0.0), Plane(), Site());
  const CameraFrame under = cam.CalcFrame(NadirPose(0, 0, -3), SunInM(0, 30), SimTime(), nullptr);
  EXPECT_FALSE(under.valid);
  EXPECT_NE(under.flag.find("below the terrain"), std::string::npos) << under.flag;
}

TEST(Camera, WritesImageDepthAndSidecar) {
  CameraConfig c = ExactDetector();
  Camera cam(c, std::make_unique<RampRenderer>(0.5, 1e-3), Plane(), Site());
  const CameraFrame f = cam.CalcFrame(NadirPose(1, 2, 100), SunInM(0, 30),
                                      SimTime::FromMicroseconds(1500000), nullptr);
  const auto dir = testing::MakeTempDir("camera_write");
  const CameraFramePaths paths = SingleFramePaths(dir, f.bits);
  EXPECT_EQ(paths.image.filename(), "image.tif");
  WriteCameraFrame(cam, f, paths);
  const Image<uint16_t> dn = ReadGrayImage(paths.image);
  EXPECT_EQ(dn.pixels, f.dn.pixels);
  const Image<float> depth = ReadFloatImage(paths.depth);
  EXPECT_EQ(depth.pixels, f.depth_m.pixels);
  const auto j = nlohmann::json::parse(ReadTextFile(paths.sidecar));
  EXPECT_EQ(j["t_us"].get<int64_t>(), 1500000);
  EXPECT_DOUBLE_EQ(j["intrinsics"]["fx"].get<double>(), cam.intrinsics().fx);
  EXPECT_NEAR(j["X_LC"]["p_m"][2].get<double>(), 100.0, 1e-6);
  EXPECT_NEAR(j["sun"]["elevation_deg_L"].get<double>(), 30.0, 1e-9);
  EXPECT_FALSE(std::filesystem::exists(paths.image.string() + ".partial"));
  // 8 bits go to PNG.
  c.bits = 8;
  Camera cam8(c, std::make_unique<RampRenderer>(0.5, 1e-3), Plane(), Site());
  const CameraFrame f8 = cam8.CalcFrame(NadirPose(1, 2, 100), SunInM(0, 30), SimTime(), nullptr);
  const CameraFramePaths p8 = SingleFramePaths(dir, 8);
  WriteCameraFrame(cam8, f8, p8);
  EXPECT_EQ(p8.image.filename(), "image.png");
  EXPECT_EQ(ReadGrayImage(p8.image).pixels, f8.dn.pixels);
}

}  // namespace
}  // namespace trnsim

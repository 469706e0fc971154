// trnsim render end to end: a small DEM written with env/dem.h, one frame.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/frames.h"
#include "core/output.h"
#include "env/dem.h"
#include "env/geo_raster.h"
#include "render/image_io.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

std::filesystem::path WriteTestDem(const std::filesystem::path& dir) {
  GeoRaster r(MakeLocalGrid(5.0 * kDegToRad, 10.0 * kDegToRad, 600.0, 600.0, 2.0));
  for (int i = 0; i < r.rows(); ++i) {
    for (int j = 0; j < r.cols(); ++j) {
      const double x = (j - 0.5 * (r.cols() - 1)) * 2.0, y = (0.5 * (r.rows() - 1) - i) * 2.0;
      const double rr = std::hypot(x, y);
      r.at(i, j) = static_cast<float>(rr < 80 ? 15.0 * (rr * rr / 6400.0 - 1.0) : 0.0);
    }
  }
  const auto path = dir / "dem.tif";
  WriteDem(r, path);
  return path;
}

void WriteCamera(const std::filesystem::path& path, const std::string& extra = "") {
  WriteFileAtomically(path,
                      "width: 96\nheight: 80\nfov_deg: 50\nbits: 12\n"
                      "mesh: {half_width_m: 250, tile_quads: 32}\n" +
                          extra);
}

TEST(RenderCli, WritesImageDepthAndSidecar) {
  const auto dir = testing::MakeTempDir("render_cli");
  const auto dem = WriteTestDem(dir);
  WriteCamera(dir / "cam.yaml");
  const auto out = dir / "frame";
  const testing::CliResult r = testing::RunCli(
      "render --dem " + dem.string() + " --pose \"0 0 200 0 0 0\" --camera " +
      (dir / "cam.yaml").string() + " --sun-az 270 --sun-el 8 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Image<uint16_t> img = ReadGrayImage(out / "image.tif");
  EXPECT_EQ(img.width, 96);
  EXPECT_EQ(img.height, 80);
  const Image<float> depth = ReadFloatImage(out / "depth.tif");
  // Centre pixel looks straight down at the crater floor: 200 + 15 m.
  const float d = depth.pixels[static_cast<size_t>(40) * 96 + 48];
  EXPECT_NEAR(d, 215.0, 0.5);
  const auto j = nlohmann::json::parse(ReadTextFile(out / "frame.json"));
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_NEAR(j["landing_frame"]["lat_deg"].get<double>(), 5.0, 1e-3);
  EXPECT_NEAR(j["sun"]["azimuth_deg_L"].get<double>(), -90.0, 1e-6);
  EXPECT_GT(j["lit_pixels"].get<int>(), 96 * 80 / 2);
  // Sun 8 deg up in the west: the bowl is shadowed up to x = R - R^2 tan(8 deg) / d = 20 m.
  double west = 0, east = 0;
  for (int u = 30; u < 40; ++u) west += img.pixels[static_cast<size_t>(40) * 96 + u];
  for (int u = 62; u < 72; ++u) east += img.pixels[static_cast<size_t>(40) * 96 + u];
  EXPECT_LT(west, 0.5 * east);
}

TEST(RenderCli, RayCastRendererGivesTheEglFrame) {
  const auto dir = testing::MakeTempDir("render_cli_raycast");
  const auto dem = WriteTestDem(dir);
  WriteCamera(dir / "cam.yaml", "noise: false\n");
  WriteCamera(dir / "rc.yaml",
              "noise: false\nrenderer: raycast\nraycast: {samples_per_pixel: 4}\n");
  auto render = [&](const std::string& cam, const std::string& flag, const std::string& out) {
    return testing::RunCli("render --dem " + dem.string() + " --pose \"0 0 200 0 0 0\" --camera " +
                           (dir / cam).string() + " --sun-az 270 --sun-el 8 " + flag + " --out " +
                           (dir / out).string());
  };
  testing::CliResult r = render("cam.yaml", "--renderer egl", "egl");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = render("cam.yaml", "--renderer raycast", "rc");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("renderer raycast"), std::string::npos) << r.output;  // logged
  const auto j = nlohmann::json::parse(ReadTextFile(dir / "rc" / "frame.json"));
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_EQ(j["renderer_backend"], "raycast");
  EXPECT_NE(j["renderer_reason"].get<std::string>().find("--renderer raycast"), std::string::npos);
  const auto je = nlohmann::json::parse(ReadTextFile(dir / "egl" / "frame.json"));
  EXPECT_EQ(je["renderer_backend"], "egl");
  // The same frame: depth to 1e-3 and the crater's shadow in the same place.
  const Image<float> de = ReadFloatImage(dir / "egl" / "depth.tif");
  const Image<float> dr = ReadFloatImage(dir / "rc" / "depth.tif");
  ASSERT_EQ(de.pixels.size(), dr.pixels.size());
  double worst = 0.0;
  for (size_t i = 0; i < de.pixels.size(); ++i) {
    ASSERT_TRUE(std::isfinite(dr.pixels[i])) << i;
    worst = std::max(worst, std::abs(double{de.pixels[i]} - dr.pixels[i]) / dr.pixels[i]);
  }
  EXPECT_LT(worst, 1e-3);
  const Image<uint16_t> ie = ReadGrayImage(dir / "egl" / "image.tif");
  const Image<uint16_t> ir = ReadGrayImage(dir / "rc" / "image.tif");
  EXPECT_NEAR(je["lit_pixels"].get<double>(), j["lit_pixels"].get<double>(), 96 * 80 * 0.02);
  double west = 0, east = 0;
  for (int u = 30; u < 40; ++u) west += ir.pixels[static_cast<size_t>(40) * 96 + u];
  for (int u = 62; u < 72; ++u) east += ir.pixels[static_cast<size_t>(40) * 96 + u];
  EXPECT_LT(west, 0.5 * east);
  EXPECT_NEAR(
      east,
      [&] {
        double e = 0;
        for (int u = 62; u < 72; ++u) e += ie.pixels[static_cast<size_t>(40) * 96 + u];
        return e;
      }(),
      0.05 * east);
  // renderer: raycast from the YAML (with anti-aliasing), and auto, both work.
  r = render("rc.yaml", "", "rc_yaml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto jy = nlohmann::json::parse(ReadTextFile(dir / "rc_yaml" / "frame.json"));
  EXPECT_EQ(jy["renderer_backend"], "raycast");
  EXPECT_EQ(jy["raycast"]["samples_per_pixel"].get<int>(), 4);
  EXPECT_NE(jy["renderer_reason"].get<std::string>().find("renderer: raycast"), std::string::npos);
  r = render("cam.yaml", "--renderer auto", "auto");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ja = nlohmann::json::parse(ReadTextFile(dir / "auto" / "frame.json"));
  EXPECT_EQ(ja["renderer_reason"].get<std::string>().rfind("auto: ", 0), 0u);
  // An unknown backend is a usage error.
  r = render("cam.yaml", "--renderer vulkan", "bad");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("vulkan"), std::string::npos) << r.output;
}

// README "Camera rendering", Backends: the example site rendered by ray casting
// with the shipped camera (the same commands, with the output in a temp folder).
TEST(RenderCli, ReadmeRayCastExampleRuns) {
  const auto dir = testing::MakeTempDir("render_cli_readme_raycast");
  const std::string src = testing::SourceDir().string();
  testing::CliResult r =
      testing::RunCli("terrain generate " + src + "/data/terrain/procedural_site.yaml --out " +
                      (dir / "site.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = testing::RunCli("render --dem " + (dir / "site.tif").string() +
                      " --pose \"250 0 300 0 0 0\" --camera " + src +
                      "/data/sensors/nav_camera.yaml --renderer raycast --sun-az 270 --sun-el 12"
                      " --out " +
                      (dir / "frame-rc").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(ReadTextFile(dir / "frame-rc" / "frame.json"));
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_EQ(j["renderer_backend"], "raycast");
  EXPECT_EQ(j["valid_pixels"].get<int>(), 512 * 512);
  EXPECT_GT(j["lit_pixels"].get<int>(), 512 * 512 / 2);
  EXPECT_TRUE(std::filesystem::exists(dir / "frame-rc" / "image.tif"));
}

TEST(RenderCli, BadInputIsOneLineAndExitTwo) {
  const auto dir = testing::MakeTempDir("render_cli_bad");
  const auto dem = WriteTestDem(dir);
  WriteCamera(dir / "cam.yaml");
  WriteCamera(dir / "typo.yaml", "exposure: {tme_s: 0.01}\n");
  const std::string base = "render --dem " + dem.string() + " --out " + (dir / "o").string();
  auto run = [&](const std::string& pose, const std::string& cam) {
    return testing::RunCli(base + " --pose \"" + pose + "\" --camera " + (dir / cam).string());
  };
  testing::CliResult r = run("0 0 -30 0 0 0", "cam.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("below the terrain"), std::string::npos) << r.output;
  r = run("0 0 200 0 0 0", "typo.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("tme_s"), std::string::npos) << r.output;
  r = run("0 0 200", "cam.yaml");
  EXPECT_EQ(r.exit_code, 2);
  // Looking up at the sky: no terrain in view, no image written.
  r = run("0 0 200 180 0 0", "cam.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no terrain in view"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "o" / "image.tif"));
}

TEST(RenderCli, RendererConfigErrorsNameTheCameraFileLineAndKey) {
  // The mesh fits 4 MiB but the mesh plus the 2048^2 shadow map do not: the
  // renderer's error names the camera file, the key's line and the key.
  const auto dir = testing::MakeTempDir("render_cli_budget");
  const auto dem = WriteTestDem(dir);
  WriteCamera(dir / "budget.yaml", "gpu_memory_budget_mb: 4\n");
  const testing::CliResult r =
      testing::RunCli("render --dem " + dem.string() + " --out " + (dir / "o").string() +
                      " --pose \"0 0 200 0 0 0\" --camera " + (dir / "budget.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("budget.yaml:6: key 'gpu_memory_budget_mb'"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace trnsim

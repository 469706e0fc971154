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

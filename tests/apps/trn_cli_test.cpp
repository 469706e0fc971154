// trnsim trn map | register | fix end to end on a small procedural terrain.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/output.h"
#include "render/image_io.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

constexpr double kGsd = 4.0;

// A 1.8 km procedural site at 4 m posts, written as a DEM by `trnsim terrain generate`.
std::filesystem::path MakeDem(const std::filesystem::path& dir) {
  WriteFileAtomically(dir / "site.yaml",
                      "site_lat_deg: 0.0\nsite_lon_deg: 0.0\nsize_m: [1800.0, 1800.0]\n"
                      "resolution_m: 4.0\nseed: 42\n"
                      "craters: {d_max_m: 400.0}\nrocks: {k: 0.0}\n"
                      "roughness: {rms_m: 2.0, reference_scale_m: 300.0}\n");
  const auto dem = dir / "dem.tif";
  const testing::CliResult r = testing::RunCli("terrain generate " + (dir / "site.yaml").string() +
                                               " --out " + dem.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dem;
}

nlohmann::json ParseLastJson(const std::string& output) {
  const size_t b = output.find('{');
  const size_t e = output.rfind('}');
  return nlohmann::json::parse(output.substr(b, e - b + 1));
}

class TrnCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: CTest runs each test of this suite in its own
    // process, possibly at the same time.
    dir_ = new std::filesystem::path(testing::MakeProgramTempDir("trn_cli"));
    dem_ = new std::filesystem::path(MakeDem(*dir_));
    const testing::CliResult r = testing::RunCli(
        "trn map --terrain " + dem_->string() +
        " --center 0,0 --size-m 1600,1600 --gsd-m 4 --sun-az 90 --sun-el 25 --camera " +
        (testing::SourceDir() / "data/sensors/nav_camera.yaml").string() + " --out " +
        (*dir_ / "map").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete dem_;
  }
  static std::filesystem::path* dir_;
  static std::filesystem::path* dem_;
};
std::filesystem::path* TrnCli::dir_ = nullptr;
std::filesystem::path* TrnCli::dem_ = nullptr;

TEST_F(TrnCli, MapWritesOrthoimageDemAndMapJson) {
  const auto map = *dir_ / "map";
  const auto j = nlohmann::json::parse(ReadTextFile(map / "map.json"));
  EXPECT_EQ(j["grid"]["cols"].get<int>(), 400);
  EXPECT_EQ(j["grid"]["rows"].get<int>(), 400);
  EXPECT_DOUBLE_EQ(j["gsd_m"].get<double>(), kGsd);
  EXPECT_DOUBLE_EQ(j["sun"]["elevation_deg"].get<double>(), 25.0);
  const Image<float> ortho = ReadFloatImage(map / "ortho.tif");
  ASSERT_EQ(ortho.width, 400);
  // Shadows exist at a 25 deg sun over craters, and lit terrain near the albedo.
  int dark = 0;
  double sum = 0;
  for (float v : ortho.pixels) {
    dark += v < 0.01f;
    sum += v;
  }
  EXPECT_GT(dark, 0);
  EXPECT_NEAR(sum / ortho.pixels.size(), 0.12 * 0.9, 0.06);
  const Image<float> dem = ReadFloatImage(map / "dem.tif");
  EXPECT_EQ(dem.width, 400);
  EXPECT_TRUE(std::filesystem::exists(map / "ortho.png"));
  // The same DEM and orthoimage as a user's map database.
  const auto user = *dir_ / "user_map";
  const testing::CliResult r = testing::RunCli(
      "trn map --dem " + (map / "dem.tif").string() + " --ortho " + (map / "ortho.png").string() +
      " --camera " + (testing::SourceDir() / "data/sensors/nav_camera.yaml").string() + " --out " +
      user.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ju = nlohmann::json::parse(ReadTextFile(user / "map.json"));
  EXPECT_EQ(ju["grid"]["cols"].get<int>(), 400);
  EXPECT_NEAR(ju["gsd_m"].get<double>(), kGsd, 1e-3);
  EXPECT_NEAR(ju["frame"]["center_lat_deg"].get<double>(),
              j["frame"]["center_lat_deg"].get<double>(), 1e-9);
  EXPECT_EQ(ReadGrayImage(user / "ortho.png").pixels, ReadGrayImage(map / "ortho.png").pixels);
  const testing::CliResult bad =
      testing::RunCli("trn map --dem " + (map / "dem.tif").string() + " --out " + user.string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
}

TEST_F(TrnCli, RegisterFindsACropAndRejectsABlankImage) {
  const auto map = *dir_ / "map";
  const Image<uint16_t> m = ReadGrayImage(map / "ortho.png");
  // A 160 x 150 crop whose pixel (0, 0) is map pixel (120, 90).
  Image<uint16_t> crop;
  crop.width = 160;
  crop.height = 150;
  for (int r = 0; r < crop.height; ++r) {
    for (int c = 0; c < crop.width; ++c)
      crop.pixels.push_back(m.pixels[(r + 90) * m.width + c + 120]);
  }
  WriteGrayImage(*dir_ / "crop.png", crop, 8);
  const auto out = *dir_ / "result.json";
  testing::CliResult r =
      testing::RunCli("trn register --map " + (map / "ortho.png").string() + " --image " +
                      (*dir_ / "crop.png").string() + " --method orb --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(ReadTextFile(out));
  ASSERT_EQ(j["status"], "ok") << j.dump();
  EXPECT_NEAR(j["image_center_in_map_px"][0].get<double>(), 120 + 79.5, 0.5);
  EXPECT_NEAR(j["image_center_in_map_px"][1].get<double>(), 90 + 74.5, 0.5);
  EXPECT_EQ(j["homography"].size(), 9u);
  EXPECT_GE(j["inliers"].get<int>(), 15);
  EXPECT_GT(j["runtime_ms"].get<double>(), 0.0);
  // With a prior.
  r = testing::RunCli("trn register --map " + (map / "ortho.png").string() + " --image " +
                      (*dir_ / "crop.png").string() +
                      " --method ncc --prior-px 205,160 --prior-sigma-px 10");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ParseLastJson(r.output)["status"], "ok") << r.output;
  // Blank.
  Image<uint16_t> blank = crop;
  std::fill(blank.pixels.begin(), blank.pixels.end(), 40);
  WriteGrayImage(*dir_ / "blank.png", blank, 8);
  r = testing::RunCli("trn register --map " + (map / "ortho.png").string() + " --image " +
                      (*dir_ / "blank.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto jb = ParseLastJson(r.output);
  EXPECT_EQ(jb["status"], "failed");
  EXPECT_FALSE(jb["reason"].get<std::string>().empty());
  // A usage error.
  r = testing::RunCli("trn register --map " + (map / "ortho.png").string() + " --image " +
                      (*dir_ / "crop.png").string() + " --prior-px 1,2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST_F(TrnCli, FixRecoversTheCameraPositionFromAnOffsetPrior) {
  WriteFileAtomically(*dir_ / "cam.yaml",
                      "width: 256\nheight: 256\nfov_deg: 40\nbits: 12\nrenderer: raycast\n"
                      "distortion: {k1: -0.02, k2: 0.0, k3: 0.0, p1: 0.0, p2: 0.0}\n");
  const auto frame = *dir_ / "frame";
  testing::CliResult r = testing::RunCli(
      "render --dem " + dem_->string() + " --site 0,0 --pose \"40 -30 1300 2 -3 20\" --camera " +
      (*dir_ / "cam.yaml").string() + " --sun-az 90 --sun-el 25 --out " + frame.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto truth = nlohmann::json::parse(ReadTextFile(frame / "frame.json"));
  const auto out = *dir_ / "fix.json";
  r = testing::RunCli("trn fix --map " + (*dir_ / "map").string() + " --image " +
                      (frame / "image.tif").string() + " --frame " +
                      (frame / "frame.json").string() +
                      " --prior-offset-m 60,-45,10 --prior-sigma-m 40 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(ReadTextFile(out));
  ASSERT_EQ(j["status"], "ok") << j.dump(2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(j["p_LC_L"][i].get<double>(), truth["X_LC"]["p_m"][i].get<double>(), kGsd)
        << "axis " << i;
    EXPECT_GT(j["sigma_enu_m"][i].get<double>(), 0.0);
    EXPECT_LT(j["sigma_enu_m"][i].get<double>(), 2 * kGsd);
  }
  EXPECT_NEAR(j["p_LC_L"][2].get<double>(), truth["X_LC"]["p_m"][2].get<double>(), 4 * kGsd);
  EXPECT_EQ(j["cov_p_M"].size(), 3u);
}

}  // namespace
}  // namespace trnsim

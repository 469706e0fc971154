// Tests of the flash-LIDAR frame files (sensors/lidar_io.h): they read back,
// and identical seeds give identical bytes.

#include "sensors/lidar_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "tests/render/lidar_terrain_doubles.h"
#include "tests/sensors/lidar_test_scene.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using namespace std::string_literals;

using testing::HoleyTerrain;
using testing::MakePlaneScene;
using testing::NadirPose;

std::string Bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

FlashLidarConfig SmallConfig() {
  FlashLidarConfig c;
  c.rows = 24;
  c.cols = 32;
  c.dropout_probability = 0.05;
  return c;
}

TEST(LidarIo, FrameFilesReadBack) {
  const auto p = MakePlaneScene(0.3, 0.1, 0.2);
  FlashLidar lidar(SmallConfig(), Rng(5));
  const FlashLidarFrame f = lidar.CalcFrameAt(NadirPose(p.L, {0, 0, 120}), SimTime(), *p.scene);
  ASSERT_GT(f.valid_count(), 600);
  ASSERT_LT(f.valid_count(), 24 * 32);  // some dropouts
  const auto dir = testing::MakeTempDir("lidar_io_frame");
  WriteFlashLidarFrame(dir, f, lidar);
  for (const char* name : {"range.tif", "range_preview.png", "cloud_S.pcd", "cloud_M.pcd",
                           "cloud_S.ply", "cloud_M.ply", "frame.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
    EXPECT_FALSE(std::filesystem::exists(dir / (std::string(name) + ".partial"))) << name;
  }
  int rows = 0, cols = 0;
  const std::vector<float> img = ReadRangeTiff(dir / "range.tif", &rows, &cols);
  ASSERT_EQ(rows, 24);
  ASSERT_EQ(cols, 32);
  for (size_t k = 0; k < img.size(); ++k) {
    if (std::isnan(f.range_m[k])) {
      EXPECT_TRUE(std::isnan(img[k]));
    } else {
      EXPECT_EQ(img[k], f.range_m[k]);
    }
  }
  const PointCloudFile s = ReadPcd(dir / "cloud_S.pcd");
  ASSERT_EQ(s.fields, (std::vector<std::string>{"x", "y", "z", "t"}));
  ASSERT_EQ(s.points.size(), static_cast<size_t>(f.valid_count()));
  const PointCloudFile m = ReadPcd(dir / "cloud_M.pcd");
  ASSERT_EQ(m.sizes[0], 8);  // float64 in M
  ASSERT_EQ(m.points.size(), s.points.size());
  const PointCloudFile ply = ReadPly(dir / "cloud_M.ply");
  ASSERT_EQ(ply.points.size(), s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(s.points[i][k], f.points_S[i][k]);
      EXPECT_EQ(m.points[i][k], f.points_M[i][k]);  // exact: doubles round-trip
      EXPECT_EQ(ply.points[i][k], f.points_M[i][k]);
    }
    // The S cloud's range is the image's range at that pixel.
    const double r = std::sqrt(s.points[i][0] * s.points[i][0] + s.points[i][1] * s.points[i][1] +
                               s.points[i][2] * s.points[i][2]);
    EXPECT_NEAR(r, img[f.point_pixel[i]], 1e-4);
  }
  const std::string json = Bytes(dir / "frame.json");
  EXPECT_NE(json.find("\"valid_pixels\": " + std::to_string(f.valid_count())), std::string::npos);
  EXPECT_THROW(ReadPcd(dir / "frame.json"), DataError);
}

TEST(LidarIo, IdenticalSeedsGiveIdenticalBytes) {
  const auto p = MakePlaneScene(0.3, 0.1, 0.2);
  const Pose X = NadirPose(p.L, {0, 0, 120});
  auto write = [&](uint64_t seed, const std::string& name) {
    FlashLidar lidar(SmallConfig(), RngStreams(seed, 0).Stream("flash_lidar"));
    const auto dir = testing::MakeTempDir(name);
    WriteFlashLidarFrame(dir, lidar.CalcFrameAt(X, SimTime(), *p.scene), lidar);
    return dir;
  };
  const auto a = write(7, "lidar_io_a"), b = write(7, "lidar_io_b"), c = write(8, "lidar_io_c");
  for (const char* name : {"range.tif", "range_preview.png", "cloud_S.pcd", "cloud_M.pcd",
                           "cloud_S.ply", "cloud_M.ply", "frame.json"}) {
    EXPECT_EQ(Bytes(a / name), Bytes(b / name)) << name;
  }
  EXPECT_NE(Bytes(a / "range.tif"), Bytes(c / "range.tif"));
}

TEST(LidarIo, HolesInTheDemAreNaNAndAbsentFromTheCloud) {
  const auto p = MakePlaneScene(0.0, 0.0, 0.0, 0.001, 5.0);
  const HoleyTerrain holey(*p.plane, 0.0, 0.0, 8.0 / Ellipsoid::Moon().a());
  const EmbreeScene scene(holey, PlanSceneLayers(holey, p.L, {}));
  FlashLidarConfig c = SmallConfig();
  c.dropout_probability = 0.0;
  FlashLidar lidar(c, Rng(1));
  const FlashLidarFrame f = lidar.CalcFrameAt(NadirPose(p.L, {0, 0, 60}), SimTime(), scene);
  const int n = c.rows * c.cols;
  EXPECT_GT(n - f.valid_count(), 20);  // the hole under the boresight
  EXPECT_TRUE(std::isnan(f.range_m[(c.rows / 2) * c.cols + c.cols / 2]));
  for (const Eigen::Vector3d& q : f.points_M) EXPECT_TRUE(q.allFinite());
  const auto dir = testing::MakeTempDir("lidar_io_holes");
  WriteFlashLidarFrame(dir, f, lidar);
  EXPECT_EQ(ReadPcd(dir / "cloud_S.pcd").points.size(), static_cast<size_t>(f.valid_count()));
}

// Malformed clouds found by the fuzzers (fuzz/corpus/pcd, fuzz/corpus/ply):
// each is a DataError, never an out-of-range read or a crash.
TEST(PointCloudFiles, MalformedHeadersAreDataErrors) {
  auto pcd_error = [](const std::string& bytes) {
    try {
      (void)ParsePcd(bytes, "bad.pcd");
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = "FIELDS x\nSIZE 4\nTYPE F\nCOUNT 1\n";
  // VIEWPOINT without values once threw std::out_of_range (exit 1).
  EXPECT_EQ(ParsePcd("VIEWPOINT\n" + head + "POINTS 0\nDATA binary\n", "v.pcd").viewpoint, "");
  // A SIZE that does not match its TYPE once read past the end of the data.
  EXPECT_NE(pcd_error("FIELDS x\nSIZE 1\nTYPE F\nPOINTS 1\nDATA binary\na").find("unsupported"),
            std::string::npos);
  EXPECT_NE(pcd_error("FIELDS x\nSIZE -4\nTYPE F\nPOINTS 1\nDATA binary\nabcd")
                .find("unsupported PCD field"),
            std::string::npos);
  // A point count whose record bytes overflow must not match the data size.
  EXPECT_NE(pcd_error(head + "POINTS 4611686018427387904\nDATA binary\n").find("data size"),
            std::string::npos);
  EXPECT_NE(pcd_error(head + "POINTS -3\nDATA binary\n").find("POINTS"), std::string::npos);
  EXPECT_NE(pcd_error(head + "POINTS 1\n").find("not terminated"), std::string::npos);
  auto ply_error = [](const std::string& bytes) {
    try {
      (void)ParsePly(bytes, "bad.ply");
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 1\n";
  EXPECT_NE(ply_error(ply + "property list uchar int i\nend_header\nabcd").find("unsupported"),
            std::string::npos);
  EXPECT_NE(ply_error(ply + "property uchar x\nend_header\na").find("unsupported"),
            std::string::npos);
  EXPECT_NE(ply_error("ply\nformat ascii 1.0\n").find("binary_little_endian"), std::string::npos);
  EXPECT_NE(ply_error("PLY\n").find("magic"), std::string::npos);
  const PointCloudFile ok = ParsePly(ply + "property float x\nend_header\n\0\0\x80?"s, "ok.ply");
  ASSERT_EQ(ok.points.size(), 1u);
  EXPECT_EQ(ok.points[0][0], 1.0);
}

}  // namespace
}  // namespace trnsim

// The gimbal scan of the hazard LIDAR (sensors/lidar_gimbal.h,
// data/sensors/hazard_lidar.yaml): its pattern, its pointing, and that a 3 x 3
// scan from 1 km slant range samples a 100 m x 100 m region at <= 0.1 m.

#include "sensors/lidar_gimbal.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "sensors/flash_lidar.h"
#include "tests/sensors/lidar_test_scene.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

TEST(LidarGimbal, SerpentinePatternAroundTheAimPoint) {
  GimbalConfig g;
  g.rows = 2;
  g.cols = 3;
  g.spacing_m = 10.0;
  g.aim_en_m = {5.0, -5.0};
  EXPECT_TRUE(testing::CompareMatrices(CalcGimbalAim(g, 0), Eigen::Vector2d(-5, -10), 1e-12));
  EXPECT_TRUE(testing::CompareMatrices(CalcGimbalAim(g, 2), Eigen::Vector2d(15, -10), 1e-12));
  EXPECT_TRUE(testing::CompareMatrices(CalcGimbalAim(g, 3), Eigen::Vector2d(15, 0), 1e-12));
  EXPECT_TRUE(testing::CompareMatrices(CalcGimbalAim(g, 5), Eigen::Vector2d(-5, 0), 1e-12));
  EXPECT_TRUE(testing::CompareMatrices(CalcGimbalAim(g, 6), CalcGimbalAim(g, 0), 1e-12));
  const GimbalConfig y = LoadGimbalConfig(
      ConfigNode::LoadString("{grid: [3, 4], spacing_m: 20, aim_en_m: [1, 2]}", "g.yaml"));
  EXPECT_EQ(y.rows, 3);
  EXPECT_EQ(y.cols, 4);
  EXPECT_THROW(LoadGimbalConfig(ConfigNode::LoadString("{grid: [0, 4]}", "g.yaml")), ConfigError);
}

TEST(LidarGimbal, AimedPoseLooksAtTheAimPointWithImageXEast) {
  const LandingFrame L(0.1, 0.4);
  const Eigen::Vector3d p = L.ToM({-600, 50, 800});
  const Eigen::Vector3d aim = L.ToM({20, -10, 3});
  const Pose X = CalcAimedX_MS(p, aim, L);
  EXPECT_TRUE(testing::CompareMatrices(X.linear().col(2), (aim - p).normalized(), 1e-12));
  EXPECT_NEAR((X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(X.linear().determinant(), 1.0, 1e-12);
  EXPECT_GT(X.linear().col(0).dot(L.R_ML().col(0)), 0.7);  // image x roughly East
  EXPECT_LT(X.linear().col(1).dot(L.R_ML().col(1)), 0.0);  // rows run south
}

TEST(LidarGimbal, NineFramesFromOneKilometreSample100mAt10cm) {
  const auto scene = testing::MakePlaneScene(0.2, 0.3, 0.0);
  const LandingFrame& L = scene.L;
  FlashLidarConfig c =
      LoadFlashLidarConfigFile(testing::SourceDir() / "data/sensors/hazard_lidar.yaml");
  c.dropout_probability = 0.0;
  c.range_noise_sigma_m = 0.0;
  FlashLidar lidar(c, Rng(3));
  const GimbalConfig g;  // 3 x 3 at 36 m
  // 1 km from the site, 37 deg from the vertical (approach geometry).
  const Eigen::Vector3d p_M = L.ToM({-600, 0, 800});
  const double half = 50.0, coarse = 0.5;
  const int n = static_cast<int>(2 * half / coarse);
  std::vector<uint8_t> hit(static_cast<size_t>(n) * n, 0);
  double worst_gsd = 0.0;
  auto inside = [&](const Eigen::Vector3d& q) {
    return std::abs(q.x()) < half && std::abs(q.y()) < half;
  };
  for (int k = 0; k < g.points(); ++k) {
    const Eigen::Vector2d a = CalcGimbalAim(g, k);
    const FlashLidarFrame f =
        lidar.CalcFrameAt(CalcAimedX_MS(p_M, L.ToM({a.x(), a.y(), 0}), L), SimTime(), *scene.scene);
    ASSERT_EQ(f.valid_count(), c.rows * c.cols);  // no pixel misses the plane
    std::vector<Eigen::Vector3d> q_L(f.points_M.size());
    for (size_t m = 0; m < q_L.size(); ++m) q_L[m] = L.ToL(f.points_M[m]);
    for (int i = 0; i < c.rows; ++i) {
      for (int j = 0; j < c.cols; ++j) {
        const Eigen::Vector3d& q = q_L[static_cast<size_t>(i) * c.cols + j];
        if (!inside(q)) continue;
        const int ci = static_cast<int>(std::floor((q.y() + half) / coarse));
        const int cj = static_cast<int>(std::floor((q.x() + half) / coarse));
        hit[static_cast<size_t>(ci) * n + cj] = 1;
        // Ground sample distance: to the next pixel along the row and the column.
        if (j + 1 < c.cols)
          worst_gsd =
              std::max(worst_gsd, (q_L[static_cast<size_t>(i) * c.cols + j + 1] - q).norm());
        if (i + 1 < c.rows)
          worst_gsd =
              std::max(worst_gsd, (q_L[static_cast<size_t>(i + 1) * c.cols + j] - q).norm());
      }
    }
  }
  // The mosaic leaves no gap in the 100 m square, sampled at <= 0.1 m.
  EXPECT_EQ(std::count(hit.begin(), hit.end(), 0), 0);
  EXPECT_LE(worst_gsd, 0.1);
  EXPECT_GT(worst_gsd, 0.07);
}

}  // namespace
}  // namespace trnsim

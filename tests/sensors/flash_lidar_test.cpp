// Tests of the flash LIDAR (sensors/flash_lidar.h) against closed forms.

#include "sensors/flash_lidar.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "tests/sensors/lidar_test_scene.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::MakePlaneScene;
using testing::NadirPose;

constexpr double kDeg = kPi / 180.0;
constexpr double kRangeTol_m = 1e-3;

FlashLidarConfig QuietConfig(int n) {
  FlashLidarConfig c;
  c.rows = c.cols = n;
  c.range_noise_sigma_m = 0.0;
  c.dropout_probability = 0.0;
  c.beam_divergence_rad = 0.0;
  c.subrays = 1;
  return c;
}

TEST(FlashLidar, RangesAndCloudsMatchAFlatPlane) {
  const auto p = MakePlaneScene(0.2, 0.3, 0.0);
  FlashLidar lidar(QuietConfig(32), Rng(1));
  const Pose X_MS = NadirPose(p.L, {0, 0, 150});
  const FlashLidarFrame f = lidar.CalcFrameAt(X_MS, SimTime(), *p.scene);
  ASSERT_EQ(f.valid_count(), 32 * 32);
  for (int i = 0; i < 32; i += 7) {
    for (int j = 0; j < 32; j += 5) {
      const Eigen::Vector3d d_M = X_MS.linear() * lidar.CalcPixelDirection(i, j);
      EXPECT_NEAR(f.range_m[i * 32 + j], p.plane->Range(X_MS.translation(), d_M), kRangeTol_m);
    }
  }
  for (size_t k = 0; k < f.points_M.size(); ++k) {
    EXPECT_NEAR(p.n_M.dot(f.points_M[k] - p.q_M), 0.0, kRangeTol_m);  // on the plane
    EXPECT_GT(f.points_S[k].z(), 0.0f);                               // boresight +z
  }
  // Image x along East, y along South for the nadir pose: the last column is
  // east of the first, the last row south of the first.
  const Eigen::Vector3d e = p.L.ToL(f.points_M.back()) - p.L.ToL(f.points_M.front());
  EXPECT_GT(e.x(), 0.0);
  EXPECT_LT(e.y(), 0.0);
}

TEST(FlashLidar, FootprintAveragingMatchesTheDivergenceOnATiltedPlane) {
  const double tilt = 30 * kDeg;
  const auto p = MakePlaneScene(0.0, 0.0, tilt);
  FlashLidarConfig c = QuietConfig(1);
  c.fov_x_rad = c.fov_y_rad = 1e-4;
  c.beam_divergence_rad = 20e-3;  // full angle
  c.subrays = 64;
  FlashLidar lidar(c, Rng(1));
  const double h = 200.0;
  const Pose X_MS = NadirPose(p.L, {0, 0, h});
  const FlashLidarFrame f = lidar.CalcFrameAt(X_MS, SimTime(), *p.scene);
  ASSERT_EQ(f.valid_count(), 1);
  // The mean over the sub-rays, each intersected with the plane in closed form.
  const std::vector<Eigen::Vector3d> dirs =
      lidar.CalcSubRayDirections(lidar.CalcPixelDirection(0, 0));
  double sum = 0, lo = 1e300, hi = -1e300;
  for (const Eigen::Vector3d& d : dirs) {
    const double r = p.plane->Range(X_MS.translation(), X_MS.linear() * d);
    sum += r;
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  EXPECT_NEAR(f.range_m[0], sum / dirs.size(), kRangeTol_m);
  EXPECT_NEAR(f.spread_m[0], hi - lo, kRangeTol_m);
  // What the divergence implies: across the tilt, the cone's edges (half-angle
  // theta) meet the plane at ranges D / cos(tilt -+ theta), D = h cos(tilt) the
  // distance to the plane. The discrete Vogel pattern's extreme sub-rays lie
  // a little inside the cone's edge and off the tilt direction, so its spread
  // is a few per cent (here 6.6 %) below the continuous cone's; within 10 %.
  const double theta = 0.5 * c.beam_divergence_rad;
  const double D = h * std::cos(tilt);
  const double cone_spread = D / std::cos(tilt + theta) - D / std::cos(tilt - theta);
  EXPECT_NEAR(f.spread_m[0], cone_spread, 0.1 * cone_spread);
  EXPECT_GT(f.spread_m[0], 2.0);  // ~2.2 m: the slope broadens the return
  // The centre ray alone sees h; the footprint mean is longer (convexity of 1/cos).
  EXPECT_GT(f.range_m[0], h);
  EXPECT_LT(f.range_m[0] - h, 0.1);
  // A thin beam has no spread.
  FlashLidarConfig thin = c;
  thin.beam_divergence_rad = 0.0;
  FlashLidar thin_lidar(thin, Rng(1));
  const FlashLidarFrame g = thin_lidar.CalcFrameAt(X_MS, SimTime(), *p.scene);
  EXPECT_NEAR(g.range_m[0], h, kRangeTol_m);
  EXPECT_NEAR(g.spread_m[0], 0.0, 1e-9);
}

TEST(FlashLidar, RangeNoiseStatisticsAndDropouts) {
  const auto p = MakePlaneScene(0.1, -0.4, 0.0);
  FlashLidarConfig c = QuietConfig(64);
  c.range_noise_sigma_m = 0.05;
  c.dropout_probability = 0.2;
  FlashLidar lidar(c, Rng(99));
  const FlashLidarFrame f = lidar.CalcFrameAt(NadirPose(p.L, {0, 0, 300}), SimTime(), *p.scene);
  const int n = 64 * 64;
  double sum = 0, sum2 = 0;
  int valid = 0;
  for (int k = 0; k < n; ++k) {
    if (std::isnan(f.range_m[k])) continue;
    const double e = f.range_m[k] - f.truth_range_m[k];
    sum += e;
    sum2 += e * e;
    ++valid;
  }
  EXPECT_EQ(valid, f.valid_count());
  // Dropouts: binomial(n, 0.2), 4 sigma.
  const double drop = 1.0 - static_cast<double>(valid) / n;
  EXPECT_NEAR(drop, 0.2, 4 * std::sqrt(0.2 * 0.8 / n));
  // Noise: mean within 4 sigma / sqrt(N), standard deviation within 4 of its
  // own standard errors (sigma / sqrt(2N)).
  const double mean = sum / valid;
  const double sd = std::sqrt(sum2 / valid - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4 * c.range_noise_sigma_m / std::sqrt(valid));
  EXPECT_NEAR(sd, c.range_noise_sigma_m, 4 * c.range_noise_sigma_m / std::sqrt(2.0 * valid));
  // Beyond the maximum range nothing returns, and the cloud is empty.
  c.max_range_m = 250.0;
  FlashLidar far(c, Rng(99));
  const FlashLidarFrame g = far.CalcFrameAt(NadirPose(p.L, {0, 0, 300}), SimTime(), *p.scene);
  EXPECT_EQ(g.valid_count(), 0);
  for (float r : g.range_m) EXPECT_TRUE(std::isnan(r));
}

TEST(FlashLidar, MotionDuringTheFrameShowsAndTheMoonFixedCloudIsCompensated) {
  const auto p = MakePlaneScene(0.0, 0.5, 0.0);
  FlashLidarConfig c = QuietConfig(16);
  c.readout_time_s = 0.1;  // rolling rows
  c.mounting.rpy_rad = Eigen::Vector3d(kPi, 0, 0);
  FlashLidar lidar(c, Rng(3));
  BodyMotion m;
  m.truth.p_MB_M = p.L.ToM({0, 0, 100});
  m.truth.R_MB = p.L.R_ML();                                 // +z_B up, boresight -z_B down
  m.truth.v_MB_M = p.L.R_ML() * Eigen::Vector3d(0, 0, -50);  // descending at 50 m/s
  const FlashLidarFrame moving = lidar.CalcFrame(m, *p.scene);
  BodyMotion still = m;
  still.truth.v_MB_M.setZero();
  const FlashLidarFrame fixed = lidar.CalcFrame(still, *p.scene);
  ASSERT_EQ(moving.valid_count(), 256);
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 16; ++j) {
      const int k = i * 16 + j;
      const double tau = c.readout_time_s * i / 16;
      EXPECT_NEAR(moving.time_offset_s[k], tau, 1e-7);
      const double cos_psi = lidar.CalcPixelDirection(i, j).z();
      EXPECT_NEAR(moving.range_m[k] - fixed.range_m[k], -50 * tau / cos_psi, kRangeTol_m);
    }
  }
  for (const Eigen::Vector3d& q : moving.points_M) {
    EXPECT_NEAR(p.n_M.dot(q - p.q_M), 0.0, kRangeTol_m);
  }
  // Raster scan: serpentine timestamps over 1 / rate.
  c.scan = ScanPattern::kRaster;
  c.readout_time_s = 0.0;
  const std::vector<float> tau = FlashLidar(c, Rng(3)).CalcTimeOffsets();
  EXPECT_FLOAT_EQ(tau[0], 0.0f);
  EXPECT_FLOAT_EQ(tau[15], 15.0f / 256 / 30);       // end of row 0
  EXPECT_FLOAT_EQ(tau[16 + 15], 16.0f / 256 / 30);  // row 1 starts at its east end
}

TEST(FlashLidar, ConfigFromYamlAndBadKeys) {
  const FlashLidarConfig c =
      LoadFlashLidarConfigFile(testing::SourceDir() / "data/sensors/flash_lidar.yaml");
  EXPECT_EQ(c.rows, 128);
  EXPECT_EQ(c.cols, 128);
  EXPECT_NEAR(c.fov_x_rad, 20 * kDeg, 1e-12);
  EXPECT_EQ(c.subrays, 4);
  EXPECT_NEAR(c.mounting.rpy_rad[0], kPi, 1e-12);
  EXPECT_THROW(LoadFlashLidarConfig(ConfigNode::LoadString("resolutoin: [4, 4]\n", "t.yaml")),
               ConfigError);
  EXPECT_THROW(LoadFlashLidarConfig(ConfigNode::LoadString("fov_deg: [200, 10]\n", "t.yaml")),
               ConfigError);
  EXPECT_THROW(LoadFlashLidarConfig(ConfigNode::LoadString("scan: spiral\n", "t.yaml")),
               ConfigError);
  EXPECT_THROW(LoadFlashLidarConfig(ConfigNode::LoadString("subrays: 2.5\n", "t.yaml")),
               ConfigError);
  EXPECT_EQ(StringToScanPattern(ScanPatternToString(ScanPattern::kRaster)), ScanPattern::kRaster);
}

}  // namespace
}  // namespace trnsim

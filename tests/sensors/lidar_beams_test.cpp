// Tests of the beam sensors: the Doppler lidar (sensors/doppler_lidar.h) and
// the multi-beam laser altimeter (sensors/laser_altimeter.h).

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "sensors/doppler_lidar.h"
#include "sensors/laser_altimeter.h"
#include "tests/sensors/lidar_test_scene.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::MakePlaneScene;

constexpr double kDeg = kPi / 180.0;

BodyMotion Hover(const LandingFrame& L, double h, const Eigen::Vector3d& v_L) {
  BodyMotion m;
  m.truth.p_MB_M = L.ToM({0, 0, h});
  m.truth.R_MB = L.R_ML();  // +z_B up
  m.truth.v_MB_M = L.R_ML() * v_L;
  return m;
}

MountingConfig DownMount(const Eigen::Vector3d& p_BS_B = Eigen::Vector3d::Zero()) {
  MountingConfig m;
  m.p_BS_B = p_BS_B;
  m.rpy_rad = Eigen::Vector3d(kPi, 0, 0);  // boresight -z_B
  return m;
}

TEST(DopplerLidar, NoiseFreeBeamsGiveTheVelocityAndRanges) {
  const auto p = MakePlaneScene(0.0, 0.0, 0.0);
  DopplerLidarConfig c;
  c.range_noise_sigma_m = c.range_bias_sigma_m = 0;
  c.velocity_noise_sigma_mps = c.velocity_bias_sigma_mps = 0;
  c.mounting = DownMount({0.5, 0, -1});
  DopplerLidar ndl(c, Rng(1));
  BodyMotion m = Hover(p.L, 500, {30, -10, -20});
  m.w_MB_M = p.L.R_ML() * Eigen::Vector3d(0, 0.02, 0.01);  // rotating: the lever arm adds velocity
  const DopplerLidarSample s = ndl.CalcSample(m, *p.scene);
  ASSERT_TRUE(s.velocity_valid);
  const Eigen::Vector3d v_expect =
      m.truth.v_MB_M + m.w_MB_M.cross(m.truth.R_MB * c.mounting.p_BS_B);
  EXPECT_TRUE(testing::CompareMatrices(s.measured_v_M, v_expect, 1e-9));
  EXPECT_TRUE(testing::CompareMatrices(s.truth_v_M, v_expect, 1e-12));
  // The sensor sits 1 m below B (p_BS_B z = -1, +z_B up): each beam 22.5 deg
  // off nadir from 499 m has range 499 / cos(22.5 deg).
  for (const DopplerBeamSample& b : s.beams) {
    EXPECT_TRUE(b.valid);
    EXPECT_NEAR(b.truth_range_m, 499.0 / std::cos(22.5 * kDeg), 1e-3);
  }
}

TEST(DopplerLidar, NoiseBiasAndCovarianceAreConsistent) {
  const auto p = MakePlaneScene(0.0, 0.0, 0.0);
  DopplerLidarConfig c;
  c.mounting = DownMount();
  c.velocity_noise_sigma_mps = 0.05;
  c.velocity_bias_sigma_mps = 0.0;
  DopplerLidar ndl(c, Rng(17));
  const BodyMotion m = Hover(p.L, 300, {5, 0, -3});
  const int n = 2000;
  double nees = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double range_err = 0.0;
  for (int i = 0; i < n; ++i) {
    const DopplerLidarSample s = ndl.CalcSample(m, *p.scene);
    ASSERT_TRUE(s.velocity_valid);
    const Eigen::Vector3d e = s.measured_v_S - s.truth_v_S;
    mean += e / n;
    nees += e.dot(s.cov_v_S.inverse() * e) / n;
    range_err += (s.beams[0].measured_range_m - s.beams[0].truth_range_m) / n;
  }
  // NEES of a 3-vector: mean 3, standard error sqrt(6 / n); 4 sigma.
  EXPECT_NEAR(nees, 3.0, 4 * std::sqrt(6.0 / n));
  // The per-beam range bias shows as the mean range error.
  EXPECT_NEAR(range_err, ndl.range_bias_m()[0], 4 * c.range_noise_sigma_m / std::sqrt(n));
  EXPECT_LT(mean.norm(), 4 * 0.05);  // loose: no velocity bias
  // Out of range: no velocity.
  const DopplerLidarSample high = ndl.CalcSample(Hover(p.L, 9000, {5, 0, -3}), *p.scene);
  EXPECT_FALSE(high.velocity_valid);
  EXPECT_TRUE(std::isnan(high.measured_v_M.x()));
}

TEST(DopplerLidar, BeamsMustSpanThreeDimensions) {
  const char* coplanar =
      "beams:\n  - {azimuth_deg: 0, off_boresight_deg: 20}\n"
      "  - {azimuth_deg: 180, off_boresight_deg: 20}\n  - {azimuth_deg: 0, off_boresight_deg: "
      "10}\n";
  EXPECT_THROW(LoadDopplerLidarConfig(ConfigNode::LoadString(coplanar, "t.yaml")), ConfigError);
  EXPECT_THROW(LoadDopplerLidarConfig(ConfigNode::LoadString("beams: []\n", "t.yaml")),
               ConfigError);
  const DopplerLidarConfig c =
      LoadDopplerLidarConfigFile(testing::SourceDir() / "data/sensors/ndl.yaml");
  EXPECT_EQ(c.beams_S.size(), 3u);
  EXPECT_NEAR(c.beams_S[1].z(), std::cos(22.5 * kDeg), 1e-12);
}

TEST(LaserAltimeter, BeamsFromYamlRangeAFlatPlane) {
  const auto p = MakePlaneScene(0.0, 0.0, 0.0);
  LaserAltimeterConfig c =
      LoadLaserAltimeterConfigFile(testing::SourceDir() / "data/sensors/laser_altimeter.yaml");
  ASSERT_EQ(c.beams_S.size(), 5u);
  c.range_noise_sigma_m = c.range_noise_fraction = c.range_bias_sigma_m = 0.0;
  c.mounting.p_BS_B.setZero();
  LaserAltimeter alt(c, Rng(2));
  const LaserAltimeterSample s = alt.CalcSample(Hover(p.L, 800, {0, 0, 0}), *p.scene);
  ASSERT_EQ(s.valid_beams, 5);
  EXPECT_NEAR(s.beams[0].measured_range_m, 800.0, 1e-3);
  for (int i = 1; i < 5; ++i) {
    EXPECT_NEAR(s.beams[i].measured_range_m, 800.0 / std::cos(15 * kDeg), 1e-3);
    EXPECT_NEAR(s.beams[i].measured_height_m, 800.0, 1e-3);
  }
  EXPECT_NEAR(s.measured_height_m, 800.0, 1e-3);
  EXPECT_THROW(LoadLaserAltimeterConfig(ConfigNode::LoadString(
                   "beams:\n  - {azimuth_deg: 0, off_boresight_deg: 95}\n", "t.yaml")),
               ConfigError);
  EXPECT_THROW(LoadLaserAltimeterConfig(ConfigNode::LoadString("rate: 5\n", "t.yaml")),
               ConfigError);
}

TEST(LaserAltimeter, NoiseAndBiasStatistics) {
  const auto p = MakePlaneScene(0.0, 0.0, 0.0);
  LaserAltimeterConfig c;
  c.mounting = DownMount();
  c.range_noise_sigma_m = 0.2;
  c.range_noise_fraction = 1e-4;
  c.range_bias_sigma_m = 0.5;
  LaserAltimeter alt(c, Rng(4));
  const int n = 4000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const LaserAltimeterSample s = alt.CalcSample(Hover(p.L, 1000, {0, 0, 0}), *p.scene);
    const double e = s.beams[0].measured_range_m - s.beams[0].truth_range_m - alt.bias_m()[0];
    sum += e;
    sum2 += e * e;
  }
  const double sigma = std::hypot(0.2, 1e-4 * 1000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4 * sigma / std::sqrt(n));
  EXPECT_NEAR(sd, sigma, 4 * sigma / std::sqrt(2.0 * n));
  EXPECT_NE(alt.bias_m()[0], 0.0);
}

}  // namespace
}  // namespace trnsim

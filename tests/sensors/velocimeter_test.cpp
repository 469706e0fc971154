#include "sensors/velocimeter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/errors.h"
#include "env/moon.h"
#include "tests/render/terrain_doubles.h"
#include "tests/sensors/stats_util.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::ConstantTerrain;
using testing::SampleStd;
using testing::SampleStdInterval99;

constexpr uint64_t kSeed = 20261212;
constexpr int kInstances = 10000;
constexpr int kSamples = 10000;

/// Truth state at geodetic (lat, lon, alt) with velocity v_enu in the local ENU frame.
KinematicState StateAt(double lat, double lon, double alt, const Eigen::Vector3d& v_enu) {
  const Ellipsoid& e = Ellipsoid::Moon();
  KinematicState s;
  s.p_MB_M = e.CalcCartesian({lat, lon, alt});
  s.v_MB_M = e.CalcRotationEnu(lat, lon) * v_enu;
  return s;
}

TEST(Velocimeter, BiasAndScaleFactorSpreadOverInstancesMatchConfig) {
  const VelocimeterConfig config;
  std::vector<double> bias[3], sf[3];
  for (int i = 0; i < kInstances; ++i) {
    const Velocimeter v(config, RngStreams(kSeed, i).Stream("velocimeter"));
    for (int k = 0; k < 3; ++k) {
      bias[k].push_back(v.bias_mps()[k]);
      sf[k].push_back(v.scale_factor()[k]);
    }
  }
  const auto bias_ci = SampleStdInterval99(config.bias_sigma_mps, kInstances);
  const auto sf_ci = SampleStdInterval99(config.scale_factor_sigma, kInstances);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(SampleStd(bias[k]), bias_ci.lo) << "component " << k;
    EXPECT_LT(SampleStd(bias[k]), bias_ci.hi) << "component " << k;
    EXPECT_GT(SampleStd(sf[k]), sf_ci.lo) << "component " << k;
    EXPECT_LT(SampleStd(sf[k]), sf_ci.hi) << "component " << k;
  }
}

TEST(Velocimeter, NoiseSigmaPerComponentMatchesConfig) {
  const ConstantTerrain flat(-300.0);
  const VelocimeterConfig config;
  Velocimeter vel(config, RngStreams(kSeed, 0).Stream("velocimeter_noise"));
  const Eigen::Vector3d v_enu(40.0, -25.0, -12.0);
  const KinematicState s = StateAt(0.5, -2.0, 800.0, v_enu);
  std::vector<double> noise[3];
  for (int i = 0; i < kSamples; ++i) {
    const VelocimeterSample m = vel.CalcSample(s, flat);
    ASSERT_TRUE(m.valid);
    ASSERT_TRUE(testing::CompareMatrices(m.truth_enu_mps, v_enu, 1e-9));
    for (int k = 0; k < 3; ++k) {
      noise[k].push_back(m.measured_enu_mps[k] - v_enu[k] * (1.0 + vel.scale_factor()[k]) -
                         vel.bias_mps()[k]);
    }
  }
  const auto ci = SampleStdInterval99(config.noise_sigma_mps, kSamples);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(SampleStd(noise[k]), ci.lo) << "component " << k;
    EXPECT_LT(SampleStd(noise[k]), ci.hi) << "component " << k;
  }
}

TEST(Velocimeter, ValidityWindowUsesHeightAboveTerrain) {
  const ConstantTerrain terrain(1000.0);  // the surface is 1 km above the ellipsoid
  Velocimeter vel(VelocimeterConfig{}, RngStreams(kSeed, 0).Stream("velocimeter"));
  const Eigen::Vector3d v(30.0, 0.0, -20.0);
  auto sample = [&](double alt, const Eigen::Vector3d& v_enu) {
    return vel.CalcSample(StateAt(0.1, 0.1, alt, v_enu), terrain);
  };
  VelocimeterSample m = sample(3500.0, v);  // 2.5 km above the terrain
  EXPECT_FALSE(m.valid);
  EXPECT_TRUE(m.measured_enu_mps.array().isNaN().all());
  EXPECT_TRUE(testing::CompareMatrices(m.truth_enu_mps, v, 1e-9));
  m = sample(2900.0, v);  // 1.9 km above the terrain
  EXPECT_TRUE(m.valid);
  EXPECT_TRUE(testing::CompareMatrices(m.measured_enu_mps, v, 0.1 * 5 + 0.03 * 5 + 0.05));
  EXPECT_FALSE(sample(1500.0, Eigen::Vector3d::Zero()).valid);       // speed 0
  EXPECT_FALSE(sample(1500.0, Eigen::Vector3d(0, 201.0, 0)).valid);  // above 200 m/s
  EXPECT_TRUE(sample(1500.0, Eigen::Vector3d(0, 199.0, 0)).valid);
}

TEST(Velocimeter, SameSeedGivesIdenticalSamples) {
  const ConstantTerrain flat(0.0);
  Velocimeter v1(VelocimeterConfig{}, RngStreams(9, 1).Stream("velocimeter"));
  Velocimeter v2(VelocimeterConfig{}, RngStreams(9, 1).Stream("velocimeter"));
  Velocimeter v3(VelocimeterConfig{}, RngStreams(9, 2).Stream("velocimeter"));
  for (int i = 0; i < 50; ++i) {
    const KinematicState s = StateAt(0.0, 0.0, 500.0, Eigen::Vector3d(10.0 + i, 2.0, -3.0));
    const VelocimeterSample m1 = v1.CalcSample(s, flat);
    const VelocimeterSample m2 = v2.CalcSample(s, flat);
    const VelocimeterSample m3 = v3.CalcSample(s, flat);
    EXPECT_EQ(m1.measured_enu_mps, m2.measured_enu_mps);
    EXPECT_NE(m1.measured_enu_mps, m3.measured_enu_mps);
  }
}

TEST(Velocimeter, ConfigLoadsAndErrorsNameTheKey) {
  const VelocimeterConfig c = LoadVelocimeterConfig(
      ConfigNode::LoadString("noise_sigma_mps: 0.01\nmax_height_m: 1500\n", "vel.yaml"));
  EXPECT_EQ(c.noise_sigma_mps, 0.01);
  EXPECT_EQ(c.max_height_m, 1500.0);
  auto error_of = [](const std::string& yaml) -> std::string {
    try {
      LoadVelocimeterConfig(ConfigNode::LoadString(yaml, "vel.yaml"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of("noise_sigma: 0.03\n").find("noise_sigma"), std::string::npos);
  EXPECT_NE(error_of("noise_sigma: 0.03\n").find("unknown key"), std::string::npos);
  EXPECT_NE(error_of("max_speed_mps: 0\n").find("max_speed_mps"), std::string::npos);
  EXPECT_NE(error_of("bias_sigma_mps: -1\n").find("bias_sigma_mps"), std::string::npos);
}

}  // namespace
}  // namespace trnsim

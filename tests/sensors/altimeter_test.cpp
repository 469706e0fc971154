#include "sensors/altimeter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/errors.h"
#include "env/moon.h"
#include "render/ray_march.h"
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

/// Truth state at geodetic (lat, lon, alt), moving at `speed` eastwards.
KinematicState StateAt(double lat, double lon, double alt, double speed = 100.0) {
  const Ellipsoid& e = Ellipsoid::Moon();
  KinematicState s;
  s.p_MB_M = e.CalcCartesian({lat, lon, alt});
  s.v_MB_M = speed * e.CalcRotationEnu(lat, lon).col(0);
  return s;
}

TEST(Altimeter, BiasAndScaleFactorSpreadOverInstancesMatchConfig) {
  const AltimeterConfig config;
  std::vector<double> bias, sf;
  for (int i = 0; i < kInstances; ++i) {
    const Altimeter alt(config, RngStreams(kSeed, i).Stream("altimeter"));
    bias.push_back(alt.bias_m());
    sf.push_back(alt.scale_factor());
  }
  const auto bias_ci = SampleStdInterval99(config.bias_sigma_m, bias.size());
  const auto sf_ci = SampleStdInterval99(config.scale_factor_sigma, sf.size());
  EXPECT_GT(SampleStd(bias), bias_ci.lo);
  EXPECT_LT(SampleStd(bias), bias_ci.hi);
  EXPECT_GT(SampleStd(sf), sf_ci.lo);
  EXPECT_LT(SampleStd(sf), sf_ci.hi);
}

/// Per-sample noise of one instance at one range, with the drawn bias and SF removed.
std::vector<double> NoiseAtRange(double range_m, double* truth_range_out) {
  const ConstantTerrain flat(0.0);
  const TerrainRayMarcher marcher(flat);
  Altimeter alt(AltimeterConfig{}, RngStreams(kSeed, 0).Stream("altimeter_noise"));
  const KinematicState s = StateAt(0.2, 1.1, range_m);
  std::vector<double> noise;
  for (int i = 0; i < kSamples; ++i) {
    const AltimeterSample m = alt.CalcSample(s, marcher, flat);
    EXPECT_TRUE(m.valid);
    *truth_range_out = m.truth_range_m;
    noise.push_back(m.measured_range_m - m.truth_range_m * (1.0 + alt.scale_factor()) -
                    alt.bias_m());
  }
  return noise;
}

TEST(Altimeter, NoiseSigmaAtTwoRangesMatchesFractionAndFloor) {
  const AltimeterConfig c;
  // At 10 m the floor dominates (0.05 m vs 0.0025 m); at 15 km the fraction (3.75 m vs 0.05 m).
  for (double range : {10.0, 15000.0}) {
    double truth = 0.0;
    const std::vector<double> noise = NoiseAtRange(range, &truth);
    EXPECT_NEAR(truth, range, 1e-3);
    const double sigma = std::hypot(c.noise_fraction_sigma * truth, c.noise_floor_sigma_m);
    const auto ci = SampleStdInterval99(sigma, noise.size());
    EXPECT_GT(SampleStd(noise), ci.lo) << "range " << range;
    EXPECT_LT(SampleStd(noise), ci.hi) << "range " << range;
  }
}

TEST(Altimeter, ValidityWindow) {
  const ConstantTerrain flat(0.0);
  const TerrainRayMarcher marcher(flat);
  Altimeter alt(AltimeterConfig{}, RngStreams(kSeed, 0).Stream("altimeter"));
  auto sample = [&](double h, double speed) {
    return alt.CalcSample(StateAt(-0.4, 2.0, h, speed), marcher, flat);
  };
  AltimeterSample m = sample(25000.0, 1600.0);  // above 20 km
  EXPECT_FALSE(m.valid);
  EXPECT_TRUE(std::isnan(m.measured_range_m));
  EXPECT_NEAR(m.truth_range_m, 25000.0, 1e-3);  // truth is still logged
  EXPECT_NEAR(m.truth_height_m, 25000.0, 1e-6);
  m = sample(19999.0, 1600.0);
  EXPECT_TRUE(m.valid);
  EXPECT_NEAR(m.measured_range_m, 19999.0, 5.0 * 19999.0 * 0.0015 + 3.0);
  EXPECT_FALSE(sample(0.5, 1.0).valid);  // below min range
  EXPECT_TRUE(sample(1.5, 1.0).valid);
  EXPECT_FALSE(sample(5000.0, 1800.0).valid);  // faster than 1750 m/s
}

TEST(Altimeter, BodyPointingUsesBoresightThroughAttitude) {
  // Equatorial plane, boresight tilted 30 deg from the body's -z; body axes = M axes
  // rotated so that -z_B points at the centre: the range is the ray-circle distance.
  const ConstantTerrain flat(0.0);
  const TerrainRayMarcher marcher(flat);
  AltimeterConfig c;
  c.pointing = AltimeterPointing::kBody;
  const double t = 30.0 * kDegToRad;
  c.boresight_B = Eigen::Vector3d(std::sin(t), 0.0, -std::cos(t));
  Altimeter alt(c, RngStreams(kSeed, 0).Stream("altimeter"));
  const double a = Ellipsoid::Moon().a(), h = 2000.0;
  KinematicState s;
  s.p_MB_M = Eigen::Vector3d(a + h, 0, 0);
  s.v_MB_M = Eigen::Vector3d(0, 10, 0);
  // B: z_B = +x_M (up), x_B = +y_M, y_B = +z_M.
  s.R_MB << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const AltimeterSample m = alt.CalcSample(s, marcher, flat);
  ASSERT_TRUE(m.valid);
  const Eigen::Vector3d d = s.R_MB * c.boresight_B;
  const double b = s.p_MB_M.dot(d), cc = s.p_MB_M.squaredNorm() - a * a;
  EXPECT_NEAR(m.truth_range_m, -b - std::sqrt(b * b - cc), 1e-3);
  EXPECT_GT(m.truth_range_m, h / std::cos(t));  // curvature lengthens the slant range
  EXPECT_NEAR(m.truth_height_m, h, 1e-6);
}

TEST(Altimeter, SameSeedGivesIdenticalSamples) {
  const ConstantTerrain flat(0.0);
  const TerrainRayMarcher marcher(flat);
  Altimeter a1(AltimeterConfig{}, RngStreams(7, 3).Stream("altimeter"));
  Altimeter a2(AltimeterConfig{}, RngStreams(7, 3).Stream("altimeter"));
  Altimeter a3(AltimeterConfig{}, RngStreams(7, 4).Stream("altimeter"));
  EXPECT_EQ(a1.bias_m(), a2.bias_m());
  EXPECT_NE(a1.bias_m(), a3.bias_m());
  for (int i = 0; i < 50; ++i) {
    const KinematicState s = StateAt(0.0, 0.0, 100.0 + 37.0 * i);
    const AltimeterSample m1 = a1.CalcSample(s, marcher, flat);
    const AltimeterSample m2 = a2.CalcSample(s, marcher, flat);
    const AltimeterSample m3 = a3.CalcSample(s, marcher, flat);
    EXPECT_EQ(m1.measured_range_m, m2.measured_range_m);
    EXPECT_NE(m1.measured_range_m, m3.measured_range_m);
  }
}

TEST(Altimeter, ConfigLoadsAndErrorsNameTheKey) {
  const AltimeterConfig c = LoadAltimeterConfig(ConfigNode::LoadString(
      "rate_hz: 10\nbias_sigma_m: 0.2\npointing: body\nboresight_B: [0, 0, -2]\n", "alt.yaml"));
  EXPECT_EQ(c.rate_hz, 10.0);
  EXPECT_EQ(c.bias_sigma_m, 0.2);
  EXPECT_EQ(c.pointing, AltimeterPointing::kBody);
  EXPECT_TRUE(testing::CompareMatrices(c.boresight_B, Eigen::Vector3d(0, 0, -1), 0.0));
  auto error_of = [](const std::string& yaml) -> std::string {
    try {
      LoadAltimeterConfig(ConfigNode::LoadString(yaml, "alt.yaml"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of("bias_sigma: 0.5\n").find("bias_sigma"), std::string::npos);
  EXPECT_NE(error_of("bias_sigma: 0.5\n").find("unknown key"), std::string::npos);
  EXPECT_NE(error_of("rate_hz: -1\n").find("rate_hz"), std::string::npos);
  EXPECT_NE(error_of("noise_floor_sigma_m: -0.1\n").find("noise_floor_sigma_m"), std::string::npos);
  EXPECT_NE(error_of("min_range_m: 30000\n").find("min_range_m"), std::string::npos);
  EXPECT_NE(error_of("pointing: sideways\n").find("alt.yaml:1: key 'pointing'"), std::string::npos)
      << error_of("pointing: sideways\n");
  EXPECT_NE(error_of("boresight_B: [0, 0, 0]\n").find("boresight_B"), std::string::npos);
}

TEST(Altimeter, PointingRoundTripsThroughItsName) {
  for (AltimeterPointing p : {AltimeterPointing::kNadir, AltimeterPointing::kBody}) {
    EXPECT_EQ(StringToAltimeterPointing(AltimeterPointingToString(p)), p);
  }
  EXPECT_EQ(AltimeterPointingToString(AltimeterPointing::kBody), "body");
  try {
    (void)StringToAltimeterPointing("sideways");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "pointing");
  }
}

}  // namespace
}  // namespace trnsim

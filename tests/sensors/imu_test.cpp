#include "sensors/imu.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/errors.h"
#include "tests/sensors/stats_util.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::kZ99;
using testing::SampleStd;
using testing::SampleStdInterval99;

constexpr uint64_t kSeed = 20261216;
constexpr int kInstances = 10000;
constexpr int kSamples = 10000;

// The default budget in SI units, worked out by hand from the datasheet units
// (1 ug = 9.80665e-6 m/s^2, 1 deg/h = pi/180/3600 rad/s, 1 deg/sqrt(h) =
// pi/180/60 rad/sqrt(s), 1 arcsec = pi/180/3600 rad).
constexpr double kAccelBias_mps2 = 0.002941995;                     // 300 ug
constexpr double kAccelVrw_mps_per_rts = 4.903325e-4;               // 50 ug/sqrt(Hz)
constexpr double kAccelBiasRw_mps2_per_rts = 9.80665e-6;            // 1 ug/sqrt(s)
constexpr double kGyroBias_radps = 4.84813681109536e-06;            // 1 deg/h
constexpr double kGyroArw_rad_per_rts = 2.0362174606600513e-05;     // 0.07 deg/sqrt(h)
constexpr double kGyroBiasRw_radps_per_rts = 2.42406840554768e-08;  // 0.005 deg/h/sqrt(s)
constexpr double kScale = 300e-6;                                   // 300 ppm
constexpr double kMisalignment_rad = 9.69627362219072e-05;          // 20 arcsec
constexpr double kConversionTolerance = 1e-12;                      // relative

/// Every error source off.
ImuConfig ZeroConfig() {
  ImuConfig c;
  c.accel_bias_ug = 0.0;
  c.accel_bias_rw_ug_per_rts = 0.0;
  c.accel_vrw_ug_per_rthz = 0.0;
  c.accel_scale_ppm = 0.0;
  c.accel_misalignment_arcsec = 0.0;
  c.gyro_bias_deg_per_h = 0.0;
  c.gyro_bias_rw_deg_per_h_per_rts = 0.0;
  c.gyro_arw_deg_per_rth = 0.0;
  c.gyro_scale_ppm = 0.0;
  c.gyro_misalignment_arcsec = 0.0;
  return c;
}

/// Checks that `x` (zero-mean normal draws) has standard deviation `sigma`:
/// the sample std inside its 99 % chi-square interval and the mean inside its
/// 99 % normal interval.
void ExpectZeroMeanWithSigma(const std::vector<double>& x, double sigma, const std::string& what) {
  ASSERT_GT(x.size(), 1u);
  const auto ci = SampleStdInterval99(sigma, x.size());
  const double s = SampleStd(x);
  EXPECT_GT(s, ci.lo) << what;
  EXPECT_LT(s, ci.hi) << what;
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  EXPECT_LT(std::abs(mean), kZ99 * sigma / std::sqrt(static_cast<double>(x.size()))) << what;
}

/// Sample correlation coefficient of two equally long series.
double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0.0, mb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= n, mb /= n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

/// 99 % bound on |r| for n independent pairs (r ~ N(0, 1/n) for large n).
double CorrelationBound99(size_t n) { return kZ99 / std::sqrt(static_cast<double>(n)); }

TEST(Imu, SigmasConvertDatasheetUnitsToSi) {
  const ImuSigmas s = ToImuSigmas(ImuConfig{});
  auto expect_rel = [](double got, double want, const char* what) {
    EXPECT_NEAR(got, want, kConversionTolerance * want) << what;
  };
  expect_rel(s.accel_bias_mps2, kAccelBias_mps2, "accel bias");
  expect_rel(s.accel_vrw_mps_per_rts, kAccelVrw_mps_per_rts, "accel VRW");
  expect_rel(s.accel_bias_rw_mps2_per_rts, kAccelBiasRw_mps2_per_rts, "accel bias RW");
  expect_rel(s.accel_scale, kScale, "accel scale");
  expect_rel(s.accel_misalignment_rad, kMisalignment_rad, "accel misalignment");
  expect_rel(s.gyro_bias_radps, kGyroBias_radps, "gyro bias");
  expect_rel(s.gyro_arw_rad_per_rts, kGyroArw_rad_per_rts, "gyro ARW");
  expect_rel(s.gyro_bias_rw_radps_per_rts, kGyroBiasRw_radps_per_rts, "gyro bias RW");
  expect_rel(s.gyro_scale, kScale, "gyro scale");
  expect_rel(s.gyro_misalignment_rad, kMisalignment_rad, "gyro misalignment");
  EXPECT_EQ(s.accel_dv_lsb_mps, 0.0);
  EXPECT_EQ(s.gyro_dtheta_lsb_rad, 0.0);
}

TEST(Imu, BiasScaleAndMisalignmentSpreadOverInstancesMatchConfig) {
  const ImuConfig config;
  std::vector<double> ab, gb, as, gs, am, gm;
  for (int i = 0; i < kInstances; ++i) {
    const Imu imu(config, RngStreams(kSeed, i).Stream("imu"));
    const ImuErrors& e = imu.errors();
    for (int k = 0; k < 3; ++k) {
      ab.push_back(e.accel_bias_mps2[k]);
      gb.push_back(e.gyro_bias_radps[k]);
      as.push_back(e.accel_scale[k]);
      gs.push_back(e.gyro_scale[k]);
      for (int j = 0; j < 3; ++j) {
        if (j == k) {
          EXPECT_EQ(e.accel_misalignment_rad(k, k), 0.0);
          EXPECT_EQ(e.gyro_misalignment_rad(k, k), 0.0);
        } else {
          am.push_back(e.accel_misalignment_rad(k, j));
          gm.push_back(e.gyro_misalignment_rad(k, j));
        }
      }
    }
    // Nothing has been sampled yet: no drift.
    EXPECT_EQ(e.accel_bias_drift_mps2, Eigen::Vector3d::Zero());
    EXPECT_EQ(e.gyro_bias_drift_radps, Eigen::Vector3d::Zero());
  }
  ExpectZeroMeanWithSigma(ab, kAccelBias_mps2, "accel bias");
  ExpectZeroMeanWithSigma(gb, kGyroBias_radps, "gyro bias");
  ExpectZeroMeanWithSigma(as, kScale, "accel scale factor");
  ExpectZeroMeanWithSigma(gs, kScale, "gyro scale factor");
  ExpectZeroMeanWithSigma(am, kMisalignment_rad, "accel misalignment");
  ExpectZeroMeanWithSigma(gm, kMisalignment_rad, "gyro misalignment");
}

TEST(Imu, MisalignmentIsAGeneralNonOrthogonalityWithIndependentTerms) {
  // A rotation error would give m_ji = -m_ij (correlation -1); the model draws
  // the six terms independently, and the two triads independently.
  const ImuConfig config;
  std::vector<double> m01, m10, m02, m20, m12, m21, g01;
  for (int i = 0; i < kInstances; ++i) {
    const ImuErrors e = Imu(config, RngStreams(kSeed, i).Stream("imu")).errors();
    m01.push_back(e.accel_misalignment_rad(0, 1));
    m10.push_back(e.accel_misalignment_rad(1, 0));
    m02.push_back(e.accel_misalignment_rad(0, 2));
    m20.push_back(e.accel_misalignment_rad(2, 0));
    m12.push_back(e.accel_misalignment_rad(1, 2));
    m21.push_back(e.accel_misalignment_rad(2, 1));
    g01.push_back(e.gyro_misalignment_rad(0, 1));
  }
  const double bound = CorrelationBound99(m01.size());
  EXPECT_LT(std::abs(Correlation(m01, m10)), bound);
  EXPECT_LT(std::abs(Correlation(m02, m20)), bound);
  EXPECT_LT(std::abs(Correlation(m12, m21)), bound);
  EXPECT_LT(std::abs(Correlation(m01, g01)), bound);
}

TEST(Imu, AppliesTheDrawnErrorsToTheTruth) {
  ImuConfig c;  // default bias, scale and misalignment; no noise, no walk
  c.accel_vrw_ug_per_rthz = 0.0;
  c.accel_bias_rw_ug_per_rts = 0.0;
  c.gyro_arw_deg_per_rth = 0.0;
  c.gyro_bias_rw_deg_per_h_per_rts = 0.0;
  Imu imu(c, RngStreams(kSeed, 1).Stream("imu"));
  const ImuErrors e = imu.errors();
  // Zero input: the bias alone.
  SimTime t = imu.period();
  ImuMeasurement m = imu.CalcMeasurement(t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(testing::CompareMatrices(m.f_B_mps2, e.accel_bias_mps2, 0.0));
  EXPECT_TRUE(testing::CompareMatrices(m.w_IB_B_radps, e.gyro_bias_radps, 0.0));
  // A large input along axis j reads, on axis i, (delta_ij + s_i delta_ij + m_ij) * input.
  constexpr double kF = 20.0, kW = 2.0;
  for (int j = 0; j < 3; ++j) {
    t += imu.period();
    m = imu.CalcMeasurement(t, kF * Eigen::Vector3d::Unit(j), kW * Eigen::Vector3d::Unit(j));
    for (int i = 0; i < 3; ++i) {
      const double want_a = (i == j ? 1.0 + e.accel_scale[i] : e.accel_misalignment_rad(i, j));
      const double want_g = (i == j ? 1.0 + e.gyro_scale[i] : e.gyro_misalignment_rad(i, j));
      EXPECT_NEAR((m.f_B_mps2[i] - e.accel_bias_mps2[i]) / kF, want_a, 1e-15) << i << j;
      EXPECT_NEAR((m.w_IB_B_radps[i] - e.gyro_bias_radps[i]) / kW, want_g, 1e-15) << i << j;
    }
  }
  // A general input through the reported matrices.
  const Eigen::Vector3d f(1.5, -3.0, 1.62), w(0.01, -0.2, 0.05);
  t += imu.period();
  m = imu.CalcMeasurement(t, f, w);
  EXPECT_TRUE(testing::CompareMatrices(m.f_B_mps2, e.accel_matrix() * f + e.accel_total_bias_mps2(),
                                       1e-14));
  EXPECT_TRUE(testing::CompareMatrices(m.w_IB_B_radps,
                                       e.gyro_matrix() * w + e.gyro_total_bias_radps(), 1e-15));
  EXPECT_TRUE(testing::CompareMatrices(m.dv_B_mps, m.f_B_mps2 * m.dt_s, 0.0));
  EXPECT_TRUE(testing::CompareMatrices(m.dtheta_B_rad, m.w_IB_B_radps * m.dt_s, 0.0));
  // The drawn scale factors and misalignments are what was configured, not zero.
  EXPECT_GT(e.accel_scale.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(e.gyro_misalignment_rad.cwiseAbs().maxCoeff(), 0.0);
}

TEST(Imu, WhiteNoiseSigmaIsDensityOverRootDtAndUncorrelatedInTime) {
  ImuConfig c = ZeroConfig();
  c.accel_vrw_ug_per_rthz = 50.0;
  c.gyro_arw_deg_per_rth = 0.07;
  const Eigen::Vector3d f(0.3, -1.2, 1.62), w(0.02, 0.0, -0.01);
  for (double rate : {100.0, 400.0}) {
    c.rate_hz = rate;
    Imu imu(c, RngStreams(kSeed, 0).Stream("imu_noise"));
    const double accel_sigma = kAccelVrw_mps_per_rts * std::sqrt(rate);
    const double gyro_sigma = kGyroArw_rad_per_rts * std::sqrt(rate);
    std::vector<std::vector<double>> na(3), ng(3);
    SimTime t;
    for (int i = 0; i < kSamples; ++i) {
      t += imu.period();
      const ImuMeasurement m = imu.CalcMeasurement(t, f, w);
      ASSERT_DOUBLE_EQ(m.dt_s, 1.0 / rate);
      for (int k = 0; k < 3; ++k) {
        na[k].push_back(m.f_B_mps2[k] - f[k]);
        ng[k].push_back(m.w_IB_B_radps[k] - w[k]);
      }
      if (i == 0) {
        EXPECT_NEAR(m.accel_sigma_mps2.x(), accel_sigma, kConversionTolerance * accel_sigma);
        EXPECT_NEAR(m.gyro_sigma_radps.z(), gyro_sigma, kConversionTolerance * gyro_sigma);
      }
    }
    std::vector<double> na_all, ng_all;
    for (int k = 0; k < 3; ++k) {
      na_all.insert(na_all.end(), na[k].begin(), na[k].end());
      ng_all.insert(ng_all.end(), ng[k].begin(), ng[k].end());
    }
    const std::string at = " at " + std::to_string(rate) + " Hz";
    ExpectZeroMeanWithSigma(na_all, accel_sigma, "accel white noise" + at);
    ExpectZeroMeanWithSigma(ng_all, gyro_sigma, "gyro white noise" + at);
    // White: no lag-1 correlation (a random walk would give r ~ 1).
    for (int k = 0; k < 3; ++k) {
      const std::vector<double> a0(na[k].begin(), na[k].end() - 1),
          a1(na[k].begin() + 1, na[k].end());
      const std::vector<double> g0(ng[k].begin(), ng[k].end() - 1),
          g1(ng[k].begin() + 1, ng[k].end());
      EXPECT_LT(std::abs(Correlation(a0, a1)), CorrelationBound99(a0.size())) << k << at;
      EXPECT_LT(std::abs(Correlation(g0, g1)), CorrelationBound99(g0.size())) << k << at;
    }
    // Axes are independent.
    EXPECT_LT(std::abs(Correlation(na[0], na[1])), CorrelationBound99(na[0].size())) << at;
  }
}

TEST(Imu, BiasRandomWalkVarianceGrowsLinearlyWithTime) {
  ImuConfig c = ZeroConfig();
  c.accel_bias_rw_ug_per_rts = 1.0;
  c.gyro_bias_rw_deg_per_h_per_rts = 0.005;
  constexpr int kRuns = 4000;
  const std::vector<int> checkpoints = {1, 10, 100, 1000};  // sample counts k
  const int last = checkpoints.back();
  // drift[c][axis-pooled], and the drift increment between the last two checkpoints.
  std::vector<std::vector<double>> da(checkpoints.size()), dg(checkpoints.size());
  std::vector<double> inc_a, inc_g;
  for (int run = 0; run < kRuns; ++run) {
    Imu imu(c, RngStreams(kSeed, run).Stream("imu"));
    SimTime t;
    size_t next = 0;
    Eigen::Vector3d a_prev = Eigen::Vector3d::Zero(), g_prev = Eigen::Vector3d::Zero();
    for (int k = 1; k <= last; ++k) {
      t += imu.period();
      // Zero truth and no other error: the measurement is the walk itself.
      const ImuMeasurement m =
          imu.CalcMeasurement(t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
      if (k != checkpoints[next]) continue;
      ASSERT_EQ(m.f_B_mps2, imu.errors().accel_bias_drift_mps2);
      ASSERT_EQ(m.w_IB_B_radps, imu.errors().gyro_bias_drift_radps);
      for (int axis = 0; axis < 3; ++axis) {
        da[next].push_back(m.f_B_mps2[axis]);
        dg[next].push_back(m.w_IB_B_radps[axis]);
        if (k == last) {
          inc_a.push_back(m.f_B_mps2[axis] - a_prev[axis]);
          inc_g.push_back(m.w_IB_B_radps[axis] - g_prev[axis]);
        }
      }
      a_prev = m.f_B_mps2;
      g_prev = m.w_IB_B_radps;
      ++next;
    }
  }
  const double dt = 0.01;
  for (size_t i = 0; i < checkpoints.size(); ++i) {
    const double t_s = checkpoints[i] * dt;  // the walk starts one period before the first sample
    const std::string at = " at t = " + std::to_string(t_s) + " s";
    ExpectZeroMeanWithSigma(da[i], kAccelBiasRw_mps2_per_rts * std::sqrt(t_s), "accel walk" + at);
    ExpectZeroMeanWithSigma(dg[i], kGyroBiasRw_radps_per_rts * std::sqrt(t_s), "gyro walk" + at);
  }
  // Independent increments: Var[b(t2) - b(t1)] = sigma^2 (t2 - t1).
  const double span_s = (checkpoints[3] - checkpoints[2]) * dt;
  ExpectZeroMeanWithSigma(inc_a, kAccelBiasRw_mps2_per_rts * std::sqrt(span_s), "accel increment");
  ExpectZeroMeanWithSigma(inc_g, kGyroBiasRw_radps_per_rts * std::sqrt(span_s), "gyro increment");
}

TEST(Imu, IntervalIsTheTimeSinceThePreviousSample) {
  ImuConfig c = ZeroConfig();
  c.accel_vrw_ug_per_rthz = 50.0;
  Imu imu(c, RngStreams(kSeed, 0).Stream("imu"));
  const Eigen::Vector3d f(0.0, 0.0, 1.62), w = Eigen::Vector3d::Zero();
  ImuMeasurement m = imu.CalcMeasurement(SimTime::FromMicroseconds(5000000), f, w);
  EXPECT_DOUBLE_EQ(m.dt_s, 0.01);  // first sample: the configured period
  m = imu.CalcMeasurement(SimTime::FromMicroseconds(5025000), f, w);
  EXPECT_DOUBLE_EQ(m.dt_s, 0.025);
  EXPECT_NEAR(m.accel_sigma_mps2.y(), kAccelVrw_mps_per_rts / std::sqrt(0.025), 1e-15);
  EXPECT_TRUE(testing::CompareMatrices(m.dv_B_mps, m.f_B_mps2 * m.dt_s, 0.0));
}

TEST(Imu, ZeroErrorConfigReproducesTruthExactly) {
  Imu imu(ZeroConfig(), RngStreams(kSeed, 0).Stream("imu"));
  EXPECT_EQ(imu.errors().accel_matrix(), Eigen::Matrix3d::Identity());
  EXPECT_EQ(imu.errors().gyro_matrix(), Eigen::Matrix3d::Identity());
  SimTime t;
  for (int i = 0; i < 100; ++i) {
    t += imu.period();
    const Eigen::Vector3d f(0.1 * i - 3.0, std::sin(0.3 * i), 1.62 + 1e-3 * i);
    const Eigen::Vector3d w(1e-3 * i, -0.02, std::cos(0.1 * i));
    const ImuMeasurement m = imu.CalcMeasurement(t, f, w);
    EXPECT_EQ(m.t, t);
    EXPECT_TRUE(m.valid);
    EXPECT_EQ(m.f_B_mps2, f);
    EXPECT_EQ(m.w_IB_B_radps, w);
    EXPECT_EQ(m.dv_B_mps, f * 0.01);
    EXPECT_EQ(m.dtheta_B_rad, w * 0.01);
    EXPECT_EQ(m.accel_sigma_mps2, Eigen::Vector3d::Zero());
    EXPECT_EQ(m.gyro_sigma_radps, Eigen::Vector3d::Zero());
  }
  EXPECT_EQ(imu.errors().accel_total_bias_mps2(), Eigen::Vector3d::Zero());
  EXPECT_EQ(imu.errors().gyro_total_bias_radps(), Eigen::Vector3d::Zero());
}

TEST(Imu, QuantisedIncrementsAreLsbMultiplesAndTrackTheTrueSum) {
  ImuConfig c = ZeroConfig();
  c.accel_dv_lsb_mps = 1e-3;
  c.gyro_dtheta_lsb_rad = 1e-6;
  Imu imu(c, RngStreams(kSeed, 0).Stream("imu"));
  const Eigen::Vector3d f(1.23456, -0.00371, 1.62), w(0.0123457, -0.000212, 3.3e-5);
  const double dt = 0.01;
  Eigen::Vector3d sum_dv = Eigen::Vector3d::Zero(), sum_dtheta = Eigen::Vector3d::Zero();
  SimTime t;
  for (int i = 1; i <= 1000; ++i) {
    t += imu.period();
    const ImuMeasurement m = imu.CalcMeasurement(t, f, w);
    for (int k = 0; k < 3; ++k) {
      const double na = m.dv_B_mps[k] / c.accel_dv_lsb_mps;
      const double ng = m.dtheta_B_rad[k] / c.gyro_dtheta_lsb_rad;
      EXPECT_NEAR(na, std::round(na), 1e-6) << i << " " << k;
      EXPECT_NEAR(ng, std::round(ng), 1e-6) << i << " " << k;
    }
    EXPECT_TRUE(testing::CompareMatrices(m.f_B_mps2, m.dv_B_mps / dt, 1e-12));
    EXPECT_TRUE(testing::CompareMatrices(m.w_IB_B_radps, m.dtheta_B_rad / dt, 1e-12));
    sum_dv += m.dv_B_mps;
    sum_dtheta += m.dtheta_B_rad;
    // The running sums stay within half an LSB of the unquantised ones.
    EXPECT_LE((sum_dv - f * dt * i).cwiseAbs().maxCoeff(), 0.5 * c.accel_dv_lsb_mps + 1e-12);
    EXPECT_LE((sum_dtheta - w * dt * i).cwiseAbs().maxCoeff(), 0.5 * c.gyro_dtheta_lsb_rad + 1e-15);
    // Quantisation noise (LSB / dt) / sqrt(12) in the reported sigma.
    EXPECT_NEAR(m.accel_sigma_mps2.x(), 0.1 / std::sqrt(12.0), 1e-12);
    EXPECT_NEAR(m.gyro_sigma_radps.x(), 1e-4 / std::sqrt(12.0), 1e-15);
  }
  // Quantisation does change single samples (f * dt is not a multiple of the LSB).
  const ImuMeasurement m = imu.CalcMeasurement(t + imu.period(), f, w);
  EXPECT_NE(m.dv_B_mps.x(), f.x() * dt);
}

/// The measured values of `n` samples along a varying truth, as raw doubles.
std::vector<double> MeasuredValues(Imu* imu, int n) {
  std::vector<double> out;
  SimTime t;
  for (int i = 0; i < n; ++i) {
    t += imu->period();
    const ImuMeasurement m = imu->CalcMeasurement(t, Eigen::Vector3d(0.1 * i, -1.0, 1.62),
                                                  Eigen::Vector3d(0.0, 1e-3 * i, 0.02));
    for (const Eigen::Vector3d* v : {&m.f_B_mps2, &m.w_IB_B_radps, &m.dv_B_mps, &m.dtheta_B_rad}) {
      out.insert(out.end(), v->data(), v->data() + 3);
    }
  }
  return out;
}

TEST(Imu, SameSeedGivesIdenticalBytesOtherStreamsDiffer) {
  const ImuConfig c;
  Imu a(c, RngStreams(7, 3).Stream("imu"));
  Imu b(c, RngStreams(7, 3).Stream("imu"));
  Imu other_run(c, RngStreams(7, 4).Stream("imu"));
  Imu other_name(c, RngStreams(7, 3).Stream("imu2"));
  const std::vector<double> va = MeasuredValues(&a, 200), vb = MeasuredValues(&b, 200);
  const std::vector<double> vr = MeasuredValues(&other_run, 200);
  const std::vector<double> vn = MeasuredValues(&other_name, 200);
  ASSERT_EQ(va.size(), vb.size());
  EXPECT_EQ(std::memcmp(va.data(), vb.data(), va.size() * sizeof(double)), 0);
  const ImuErrors &ea = a.errors(), &eb = b.errors();
  EXPECT_TRUE(ea.accel_bias_mps2 == eb.accel_bias_mps2 && ea.accel_scale == eb.accel_scale &&
              ea.accel_misalignment_rad == eb.accel_misalignment_rad &&
              ea.accel_bias_drift_mps2 == eb.accel_bias_drift_mps2 &&
              ea.gyro_bias_radps == eb.gyro_bias_radps && ea.gyro_scale == eb.gyro_scale &&
              ea.gyro_misalignment_rad == eb.gyro_misalignment_rad &&
              ea.gyro_bias_drift_radps == eb.gyro_bias_drift_radps);
  int same_run = 0, same_name = 0;
  for (size_t i = 0; i < va.size(); ++i) {
    same_run += va[i] == vr[i];
    same_name += va[i] == vn[i];
  }
  EXPECT_EQ(same_run, 0);
  EXPECT_EQ(same_name, 0);
  EXPECT_NE(a.errors().accel_bias_mps2, other_run.errors().accel_bias_mps2);
  EXPECT_NE(a.errors().gyro_bias_radps, other_name.errors().gyro_bias_radps);
}

TEST(Imu, ShippedYamlHasEveryKeyAtTheDefaults) {
  const std::filesystem::path path = testing::SourceDir() / "data/sensors/imu.yaml";
  const ConfigNode node = ConfigNode::LoadFile(path);
  const std::vector<std::string> keys = {"name",
                                         "rate_hz",
                                         "accel_bias_ug",
                                         "accel_bias_rw_ug_per_rts",
                                         "accel_vrw_ug_per_rthz",
                                         "accel_scale_ppm",
                                         "accel_misalignment_arcsec",
                                         "accel_dv_lsb_mps",
                                         "gyro_bias_deg_per_h",
                                         "gyro_bias_rw_deg_per_h_per_rts",
                                         "gyro_arw_deg_per_rth",
                                         "gyro_scale_ppm",
                                         "gyro_misalignment_arcsec",
                                         "gyro_dtheta_lsb_rad"};
  EXPECT_EQ(node.Keys(), keys);
  const ImuConfig c = LoadImuConfigFile(path), d;
  EXPECT_EQ(c.name, d.name);
  EXPECT_EQ(c.rate_hz, d.rate_hz);
  EXPECT_EQ(c.accel_bias_ug, d.accel_bias_ug);
  EXPECT_EQ(c.accel_bias_rw_ug_per_rts, d.accel_bias_rw_ug_per_rts);
  EXPECT_EQ(c.accel_vrw_ug_per_rthz, d.accel_vrw_ug_per_rthz);
  EXPECT_EQ(c.accel_scale_ppm, d.accel_scale_ppm);
  EXPECT_EQ(c.accel_misalignment_arcsec, d.accel_misalignment_arcsec);
  EXPECT_EQ(c.accel_dv_lsb_mps, d.accel_dv_lsb_mps);
  EXPECT_EQ(c.gyro_bias_deg_per_h, d.gyro_bias_deg_per_h);
  EXPECT_EQ(c.gyro_bias_rw_deg_per_h_per_rts, d.gyro_bias_rw_deg_per_h_per_rts);
  EXPECT_EQ(c.gyro_arw_deg_per_rth, d.gyro_arw_deg_per_rth);
  EXPECT_EQ(c.gyro_scale_ppm, d.gyro_scale_ppm);
  EXPECT_EQ(c.gyro_misalignment_arcsec, d.gyro_misalignment_arcsec);
  EXPECT_EQ(c.gyro_dtheta_lsb_rad, d.gyro_dtheta_lsb_rad);
}

TEST(Imu, ConfigLoadsAndErrorsNameTheKey) {
  const ImuConfig c = LoadImuConfig(ConfigNode::LoadString(
      "name: imu_b\nrate_hz: 200\naccel_bias_ug: 3000\ngyro_arw_deg_per_rth: 0.7\n"
      "gyro_dtheta_lsb_rad: 1.0e-6\n",
      "imu.yaml"));
  EXPECT_EQ(c.name, "imu_b");
  EXPECT_EQ(c.rate_hz, 200.0);
  EXPECT_EQ(c.accel_bias_ug, 3000.0);
  EXPECT_EQ(c.gyro_arw_deg_per_rth, 0.7);
  EXPECT_EQ(c.gyro_dtheta_lsb_rad, 1e-6);
  EXPECT_EQ(c.gyro_scale_ppm, ImuConfig{}.gyro_scale_ppm);  // absent: default
  auto error_of = [](const std::string& yaml) -> std::string {
    try {
      LoadImuConfig(ConfigNode::LoadString(yaml, "imu.yaml"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  auto names = [](const std::string& message, const std::string& key) {
    return message.find("key '" + key + "'") != std::string::npos;
  };
  EXPECT_TRUE(names(error_of("accel_bias: 300\n"), "accel_bias"));
  EXPECT_NE(error_of("accel_bias: 300\n").find("unknown key"), std::string::npos);
  EXPECT_NE(error_of("\n\naccel_bias: 300\n").find("imu.yaml:3"), std::string::npos);
  for (const char* key :
       {"accel_bias_ug", "accel_bias_rw_ug_per_rts", "accel_vrw_ug_per_rthz", "accel_scale_ppm",
        "accel_misalignment_arcsec", "accel_dv_lsb_mps", "gyro_bias_deg_per_h",
        "gyro_bias_rw_deg_per_h_per_rts", "gyro_arw_deg_per_rth", "gyro_scale_ppm",
        "gyro_misalignment_arcsec", "gyro_dtheta_lsb_rad"}) {
    EXPECT_TRUE(names(error_of(std::string(key) + ": -1\n"), key)) << key;
    EXPECT_TRUE(names(error_of(std::string(key) + ": .nan\n"), key)) << key;
    EXPECT_TRUE(names(error_of(std::string(key) + ": fast\n"), key)) << key;
  }
  EXPECT_TRUE(names(error_of("rate_hz: 0\n"), "rate_hz"));
  EXPECT_TRUE(names(error_of("rate_hz: -100\n"), "rate_hz"));
  EXPECT_TRUE(names(error_of("accel_misalignment_arcsec: 7200\n"), "accel_misalignment_arcsec"));
  EXPECT_TRUE(names(error_of("name: ''\n"), "name"));
  EXPECT_EQ(error_of("gyro_scale_ppm: 0\nrate_hz: 1000\n"), "no error");
}

TEST(Imu, ValidateAndConstructorThrowConfigErrorNamingTheKey) {
  auto key_of = [](const ImuConfig& c) -> std::string {
    try {
      c.Validate();
    } catch (const ConfigError& e) {
      return e.key();
    }
    return "";
  };
  EXPECT_EQ(key_of(ImuConfig{}), "");
  ImuConfig c;
  c.gyro_scale_ppm = -1.0;
  EXPECT_EQ(key_of(c), "gyro_scale_ppm");
  c = ImuConfig{};
  c.rate_hz = 0.0;
  EXPECT_EQ(key_of(c), "rate_hz");
  c = ImuConfig{};
  c.accel_vrw_ug_per_rthz = std::nan("");
  EXPECT_EQ(key_of(c), "accel_vrw_ug_per_rthz");
  EXPECT_THROW(Imu(c, RngStreams(kSeed, 0).Stream("imu")), ConfigError);
}

}  // namespace
}  // namespace trnsim

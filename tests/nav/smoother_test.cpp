// The sliding-window smoother (nav/smoother.h) on the synthetic flights of
// tests/nav/fly_util.h: convergence within its covariance (NEES over seeds
// in the chi-square band), agreement with the EKF on a linear-Gaussian case,
// marginalisation against the batch solution, gating, dropouts, determinism.

#include "nav/smoother.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/config.h"
#include "core/errors.h"
#include "tests/nav/fly_util.h"

namespace trnsim {
namespace {

using navtest::ExpectConsistent;
using navtest::Fly;
using navtest::Outcome;
using navtest::Scenario;

NavFilterConfig SmootherConfig(int window = 20) {
  NavFilterConfig c = navtest::TestConfig(NavEstimator::kSmoother);
  c.smoother.window_keyframes = window;
  return c;
}

void ExpectWithinSigma(const Outcome& o, double k = 4.0) {
  const Eigen::Matrix<double, 6, 1> sigma = o.covariance.diagonal().cwiseSqrt();
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(o.error[i]), k * sigma[i]) << i;
}

TEST(NavSmoother, StraightLineConvergesWithinCovariance) {
  const Scenario sc;
  const Outcome o = Fly(sc, 7, SmootherConfig());
  const Eigen::Matrix<double, 6, 1> sigma = o.covariance.diagonal().cwiseSqrt();
  EXPECT_LT(sigma.head<3>().maxCoeff(), 5.0);
  EXPECT_LT(sigma.tail<3>().maxCoeff(), 0.1);
  ExpectWithinSigma(o);
  for (const NavUpdateRecord& u : o.updates) EXPECT_TRUE(u.accepted) << u.type << " " << u.reason;
  ExpectConsistent(sc, 20, SmootherConfig());
}

TEST(NavSmoother, KeplerArcConvergesWithinCovariance) {
  Scenario sc;
  sc.straight_line = false;
  sc.duration_s = 600.0;
  sc.imu_rate_hz = 5.0;
  sc.trn_period_s = 60.0;
  sc.trn_sigma_m = 20.0;
  const Outcome o = Fly(sc, 7, SmootherConfig());
  EXPECT_LT(o.covariance.diagonal().head<3>().cwiseSqrt().maxCoeff(), 30.0);
  ExpectWithinSigma(o);
  ExpectConsistent(sc, 10, SmootherConfig());
}

TEST(NavSmoother, GravityErrorStateKeepsTheKeplerArcConsistent) {
  navtest::ExpectGravityErrorStateConsistent(SmootherConfig(), 10);
}

// Position fixes and velocities on a straight line without gravity: a
// linear-Gaussian problem, where the newest state of a fixed-lag smoother is
// the Kalman filter's.
TEST(NavSmoother, AgreesWithTheEkfOnALinearGaussianCase) {
  Scenario sc;
  sc.altimeter = false;
  sc.trn_period_s = 2.0;
  sc.duration_s = 40.0;
  NavFilterConfig e = navtest::TestConfig(NavEstimator::kEkf);
  NavFilterConfig s = SmootherConfig();
  for (NavFilterConfig* c : {&e, &s}) c->velocimeter_scale_sigma = 1e-6;  // no bilinear term
  const Outcome a = Fly(sc, 21, e), b = Fly(sc, 21, s);
  const Eigen::Matrix<double, 6, 1> sigma = a.covariance.diagonal().cwiseSqrt();
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(b.error[i], a.error[i], 0.05 * sigma[i]) << i;
    EXPECT_NEAR(std::sqrt(b.covariance(i, i)), sigma[i], 0.05 * sigma[i]) << i;
  }
}

// Marginalising the oldest keyframes keeps their information: a window of 4
// keyframes ends where the whole-flight batch (a window longer than the
// flight) ends.
TEST(NavSmoother, MarginalizationKeepsTheBatchInformation) {
  Scenario sc;
  sc.duration_s = 20.0;
  sc.trn_period_s = 3.0;
  const Outcome batch = Fly(sc, 5, SmootherConfig(200));
  const Outcome windowed = Fly(sc, 5, SmootherConfig(4));
  const Eigen::Matrix<double, 6, 1> sigma = batch.covariance.diagonal().cwiseSqrt();
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(windowed.error[i], batch.error[i], 0.02 * sigma[i]) << i;
    EXPECT_NEAR(std::sqrt(windowed.covariance(i, i)), sigma[i], 0.02 * sigma[i]) << i;
  }
}

TEST(NavSmoother, Deterministic) {
  const Scenario sc;
  const Outcome a = Fly(sc, 3, SmootherConfig()), b = Fly(sc, 3, SmootherConfig());
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.covariance, b.covariance);
  EXPECT_EQ(a.updates.size(), b.updates.size());
}

TEST(NavSmoother, GatingRejectsTrnOutliers) {
  navtest::ExpectGatingRejectsTrnOutliers(SmootherConfig());
}

TEST(NavSmoother, AnOverconfidentEstimateIsResetToAgreeingFixes) {
  navtest::ExpectResetToTheTrnFixes(SmootherConfig());
}

TEST(NavSmoother, CovarianceGrowsDuringAltimeterDropout) {
  navtest::ExpectCovarianceGrowsDuringAltimeterDropout(SmootherConfig());
}

TEST(NavSmoother, ConfigNamesTheKey) {
  auto error_of = [](const std::string& yaml) -> std::string {
    try {
      LoadNavFilterConfig(ConfigNode::LoadString(yaml, "nav.yaml").Child("nav"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const NavFilterConfig c = LoadNavFilterConfig(
      ConfigNode::LoadString("nav: {estimator: smoother, smoother: {window_keyframes: 8}}",
                             "nav.yaml")
          .Child("nav"));
  EXPECT_EQ(c.estimator, NavEstimator::kSmoother);
  EXPECT_EQ(c.smoother.window_keyframes, 8);
  EXPECT_NE(
      error_of("nav: {smoother: {window_keyframes: 1}}").find("nav.smoother.window_keyframes"),
      std::string::npos);
  EXPECT_NE(error_of("nav: {smoother: {rate: 1}}").find("nav.smoother.rate"), std::string::npos);
  EXPECT_NE(error_of("nav: {estimator: smoother, accel_bias_walk_mps2_rts: 0}")
                .find("nav.accel_bias_walk_mps2_rts"),
            std::string::npos);
}

}  // namespace
}  // namespace trnsim

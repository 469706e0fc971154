// The navigation EKF (nav/ekf.h) on synthetic measurements: a truth
// trajectory integrated with the filter's own dynamics, sensors drawn from
// seeded streams with the error models the filter assumes, and the estimate
// checked against truth within its covariance (NEES over seeds in the
// chi-square band), gating, dropouts and determinism.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/errors.h"
#include "core/rng.h"
#include "env/gravity.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "nav/ekf.h"
#include "nav/nav_models.h"
#include "tests/nav/fly_util.h"
#include "tests/sensors/stats_util.h"

namespace trnsim {
namespace {

using navtest::ExpectConsistent;
using navtest::Fly;
using navtest::Outcome;
using navtest::Scenario;
using navtest::TestConfig;
using navtest::ZeroGravity;
TEST(NavEkf, StraightLineConvergesWithinCovariance) {
  const Scenario sc;
  const Outcome o = Fly(sc, 7);
  // From 300 m along-track knowledge to metres: the fixes and the aiding.
  const Eigen::Matrix<double, 6, 1> sigma = o.covariance.diagonal().cwiseSqrt();
  EXPECT_LT(sigma.head<3>().maxCoeff(), 5.0);
  EXPECT_LT(sigma.tail<3>().maxCoeff(), 0.1);
  for (int k = 0; k < 6; ++k) EXPECT_LT(std::abs(o.error[k]), 4.0 * sigma[k]) << k;
  // Every valid update accepted.
  for (const NavUpdateRecord& u : o.updates) EXPECT_TRUE(u.accepted) << u.type << " " << u.reason;
  ExpectConsistent(sc, 20);
}

TEST(NavEkf, KeplerArcConvergesWithinCovariance) {
  Scenario sc;
  sc.straight_line = false;
  sc.duration_s = 600.0;
  sc.imu_rate_hz = 5.0;
  sc.trn_period_s = 60.0;
  sc.trn_sigma_m = 20.0;
  const Outcome o = Fly(sc, 7);
  const Eigen::Matrix<double, 6, 1> sigma = o.covariance.diagonal().cwiseSqrt();
  EXPECT_LT(sigma.head<3>().maxCoeff(), 30.0);
  for (int k = 0; k < 6; ++k) EXPECT_LT(std::abs(o.error[k]), 4.0 * sigma[k]) << k;
  ExpectConsistent(sc, 20);
}

TEST(NavEkf, GravityErrorStateKeepsTheKeplerArcConsistent) {
  navtest::ExpectGravityErrorStateConsistent(TestConfig(), 20);
}

// The Gauss-Markov step: stationary at its sigma at any speed, frozen when
// hovering, off with sigma 0.
TEST(NavEkf, GravityErrorStepIsStationary) {
  NavFilterConfig c = TestConfig();
  c.gravity_error_sigma_mps2 = 3e-4;
  c.gravity_error_length_m = 4e5;
  for (double speed : {0.0, 1.0, 1650.0, 1e6}) {
    const navmodel::GravityErrorStep g = navmodel::CalcGravityErrorStep(c, speed, 0.7);
    const double var = 9e-8;
    EXPECT_NEAR(g.phi * g.phi * var + g.q, var, 1e-20) << speed;
  }
  EXPECT_EQ(navmodel::CalcGravityErrorStep(c, 0.0, 10.0).phi, 1.0);
  EXPECT_EQ(navmodel::CalcGravityErrorStep(c, 0.0, 10.0).q, 0.0);
  EXPECT_NEAR(navmodel::CalcGravityErrorStep(c, 1000.0, 400.0).phi, std::exp(-1.0), 1e-15);
  c.gravity_error_sigma_mps2 = 0.0;
  EXPECT_EQ(navmodel::CalcGravityErrorStep(c, 1650.0, 1.0).q, 0.0);
}

TEST(NavEkf, Deterministic) {
  const Scenario sc;
  const Outcome a = Fly(sc, 3), b = Fly(sc, 3);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.covariance, b.covariance);
  EXPECT_EQ(a.updates.size(), b.updates.size());
}

TEST(NavEkf, GatingRejectsTrnOutliers) { navtest::ExpectGatingRejectsTrnOutliers(TestConfig()); }

TEST(NavEkf, AnOverconfidentEstimateIsResetToAgreeingFixes) {
  navtest::ExpectResetToTheTrnFixes(TestConfig());
}

TEST(NavEkf, CovarianceGrowsDuringAltimeterDropout) {
  navtest::ExpectCovarianceGrowsDuringAltimeterDropout(TestConfig());
}

TEST(NavEkf, RangeToMapOnAPlane) {
  // A sloped map: the range along a slanted beam matches the plane's.
  class Tilted final : public TerrainSource {
   public:
    double CalcHeight(double lat, double lon) const override {
      return 100.0 + 0.1 * (lon - 0.41) * Ellipsoid::Moon().a() + 0.0 * lat;
    }
    bool Covers(double, double) const override { return true; }
    GeoBox bounds() const override { return GeoBox{}; }
    double resolution_m() const override { return 10.0; }
    std::string description() const override { return "tilted"; }
  } map;
  ZeroGravity g;
  const Ekf ekf(TestConfig(), g, map);
  const Ellipsoid& E = Ellipsoid::Moon();
  const Eigen::Vector3d p = E.CalcCartesian(Geodetic{0.0, 0.41, 1100.0});
  const Eigen::Matrix3d R = E.CalcRotationEnu(0.0, 0.41);
  const Eigen::Vector3d d = (R * Eigen::Vector3d(0.3, 0.0, -1.0)).normalized();
  double r = 0;
  Eigen::Vector3d n;
  ASSERT_EQ(ekf.CalcRangeToMap(p, d, 10.0, 10.0, &r, &n), "");
  // Plane h = 100 + 0.1 east through the point below p: 1000 m above it,
  // the beam drops 1/sqrt(1.09) per metre and moves 0.3/sqrt(1.09) east.
  const double expected = 1000.0 / (1.0 + 0.1 * 0.3) * std::sqrt(1.09);
  EXPECT_NEAR(r, expected, 0.5);
  EXPECT_NEAR((R.transpose() * n).x(), -0.1 / std::sqrt(1.01), 2e-3);
  // Pointing up: no range.
  EXPECT_NE(ekf.CalcRangeToMap(p, -d, 10.0, 10.0, &r, &n), "");
}

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadNavFilterConfig(ConfigNode::LoadString(yaml, "nav.yaml").Child("nav"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(NavFilterConfig, ValidatesNamingTheKey) {
  const NavFilterConfig c = LoadNavFilterConfig(
      ConfigNode::LoadString("nav: {estimator: ekf, initial_knowledge: {along_track_m: 200}}",
                             "nav.yaml")
          .Child("nav"));
  EXPECT_EQ(c.initial_knowledge.along_track_m, 200.0);
  EXPECT_EQ(c.initial_knowledge.cross_track_m, 100.0);
  EXPECT_NE(ErrorOf("nav: {initial_knowledge: {along_track_m: -1}}")
                .find("nav.initial_knowledge.along_track_m"),
            std::string::npos);
  EXPECT_NE(ErrorOf("nav: {initial_knowledge: {along: 1}}").find("nav.initial_knowledge.along"),
            std::string::npos);
  EXPECT_NE(ErrorOf("nav: {estimator: ukf}").find("nav.estimator"), std::string::npos);
  EXPECT_NE(ErrorOf("nav: {trn_reset_after: -1}").find("nav.trn_reset_after"), std::string::npos);
  EXPECT_EQ(
      LoadNavFilterConfig(ConfigNode::LoadString("nav: {}", "n.yaml").Child("nav")).trn_reset_after,
      3);
  EXPECT_NE(ErrorOf("nav: {gate_probability: 1.5}").find("nav.gate_probability"),
            std::string::npos);
  // Written back in full, and read again to the same values.
  const std::string text = "nav: {" + FormatNavFilterConfig(c) + "}";
  const NavFilterConfig d =
      LoadNavFilterConfig(ConfigNode::LoadString(text, "nav.yaml").Child("nav"));
  EXPECT_EQ(FormatNavFilterConfig(d), FormatNavFilterConfig(c));
}

// nav.baseline: the EKF beside the smoother by default, nothing beside the
// EKF; never the flying estimator itself.
TEST(NavFilterConfig, BaselineDefaultsAndErrors) {
  auto load = [](const std::string& yaml) {
    return LoadNavFilterConfig(ConfigNode::LoadString(yaml, "nav.yaml").Child("nav"));
  };
  EXPECT_FALSE(load("nav: {estimator: ekf}").baseline.has_value());
  EXPECT_EQ(load("nav: {estimator: smoother}").baseline, NavEstimator::kEkf);
  EXPECT_FALSE(load("nav: {estimator: smoother, baseline: none}").baseline.has_value());
  EXPECT_EQ(load("nav: {estimator: ekf, baseline: smoother}").baseline, NavEstimator::kSmoother);
  EXPECT_NE(ErrorOf("nav: {estimator: ekf, baseline: ekf}").find("nav.baseline"),
            std::string::npos);
  EXPECT_NE(ErrorOf("nav: {baseline: ukf}").find("nav.baseline"), std::string::npos);
  // The smoother as the baseline needs the bias random walk, as when it flies.
  EXPECT_NE(ErrorOf("nav: {baseline: smoother, accel_bias_walk_mps2_rts: 0}")
                .find("nav.accel_bias_walk_mps2_rts"),
            std::string::npos);
  for (const char* yaml :
       {"nav: {estimator: smoother}", "nav: {estimator: ekf, baseline: smoother}",
        "nav: {estimator: smoother, baseline: none}"}) {
    const NavFilterConfig c = load(yaml);
    const NavFilterConfig d = load("nav: {" + FormatNavFilterConfig(c) + "}");
    EXPECT_EQ(d.baseline, c.baseline) << yaml;
    EXPECT_EQ(FormatNavFilterConfig(d), FormatNavFilterConfig(c)) << yaml;
  }
}

// SummarizeNis: the accepted updates only; for NIS drawn from the
// chi-square of their dimension the mean lies in its 95 % band (about 95 %
// of the time), and for NIS twice too large it does not.
TEST(NavFilter, NisSummaryAndItsBand) {
  Rng rng(5);
  std::vector<NavUpdateRecord> updates;
  auto add = [&](const char* type, int dim, double nis, bool accepted) {
    NavUpdateRecord u;
    u.type = type;
    u.dim = dim;
    u.nis = nis;
    u.accepted = accepted;
    updates.push_back(u);
  };
  auto chi2 = [&](int dim) {
    double x = 0.0;
    for (int k = 0; k < dim; ++k) x += std::pow(rng.Normal(), 2);
    return x;
  };
  for (int i = 0; i < 2000; ++i) {
    add("altimeter", 1, chi2(1), true);
    add("velocimeter", 3, 2.0 * chi2(3), true);  // covariance half the truth: twice the NIS
  }
  add("altimeter", 1, 1e6, false);  // rejected: left out
  add("trn", 0, 0.0, false);        // invalid: no accepted trn update, no entry
  const std::map<std::string, NisSummary> nis = SummarizeNis(updates);
  ASSERT_EQ(nis.size(), 2u);  // no accepted trn update: left out
  const NisSummary& alt = nis.at("altimeter");
  EXPECT_EQ(alt.count, 2000);
  EXPECT_EQ(alt.dof_per_update, 1.0);
  EXPECT_TRUE(alt.in_band()) << alt.mean;
  // The band of the mean of 2000 chi-square(1): 1 -+ 1.96 sqrt(2 / 2000).
  EXPECT_NEAR(alt.band_lo, 1.0 - 1.96 * std::sqrt(2.0 / 2000), 0.005);
  EXPECT_NEAR(alt.band_hi, 1.0 + 1.96 * std::sqrt(2.0 / 2000), 0.005);
  const NisSummary& vel = nis.at("velocimeter");
  EXPECT_EQ(vel.dof_per_update, 3.0);
  EXPECT_NEAR(vel.mean, 6.0, 0.3);
  EXPECT_FALSE(vel.in_band());
  EXPECT_LT(vel.band_hi, 3.2);
}

TEST(NavFilterConfig, InitialKnowledgeFrame) {
  InitialKnowledgeConfig k;
  const Eigen::Vector3d p(1.8e6, 0, 0), v(0, 1600, 0);
  const Eigen::Matrix<double, 6, 6> P = CalcInitialKnowledgeCovariance(k, p, v);
  EXPECT_NEAR(std::sqrt(P(0, 0)), 50.0, 1e-9);   // radial: x
  EXPECT_NEAR(std::sqrt(P(1, 1)), 300.0, 1e-9);  // along-track: y
  EXPECT_NEAR(std::sqrt(P(2, 2)), 100.0, 1e-9);  // cross-track: z
  EXPECT_NEAR(std::sqrt(P(4, 4)), 0.1, 1e-12);
}

TEST(NavFilterConfig, ChiSquareQuantile) {
  EXPECT_NEAR(CalcChiSquareQuantile(1, 0.95), 3.841, 2e-3);
  EXPECT_NEAR(CalcChiSquareQuantile(2, 0.95), 5.991, 2e-3);
  EXPECT_NEAR(CalcChiSquareQuantile(3, 0.95), 7.815, 2e-3);
  EXPECT_NEAR(CalcChiSquareQuantile(3, 0.9999), 21.108, 2e-3);
  EXPECT_NEAR(CalcChiSquareQuantile(10, 0.95), 18.307, 0.05);
}

}  // namespace
}  // namespace trnsim

#pragma once
// Synthetic flights for the navigation estimators (nav/ekf.h, nav/smoother.h):
// a truth trajectory integrated with the filters' own dynamics, sensors drawn
// from seeded streams with the error models the filters assume.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.h"
#include "env/gravity.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "nav/nav_filter.h"
#include "nav/nav_models.h"
#include "tests/sensors/stats_util.h"

namespace trnsim::navtest {

class ZeroGravity final : public GravityModel {
 public:
  double CalcPotential(const Eigen::Vector3d&) const override { return 0.0; }
  Eigen::Vector3d CalcAcceleration(const Eigen::Vector3d&) const override {
    return Eigen::Vector3d::Zero();
  }
  double gm() const override { return 0.0; }
  int degree() const override { return 0; }
  std::string description() const override { return "zero"; }
};

// Range from p along d to the reference ellipsoid (the flat map h = 0).
inline double RangeToEllipsoid(const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  const double a = Ellipsoid::Moon().a(), b = Ellipsoid::Moon().b();
  const Eigen::Vector3d s(1.0 / a, 1.0 / a, 1.0 / b);
  const Eigen::Vector3d ps = p.cwiseProduct(s), ds = d.cwiseProduct(s);
  const double A = ds.squaredNorm(), B = 2.0 * ps.dot(ds), C = ps.squaredNorm() - 1.0;
  return (-B - std::sqrt(B * B - 4.0 * A * C)) / (2.0 * A);
}

struct Scenario {
  bool straight_line = true;  // false: a Kepler arc on point-mass gravity
  double duration_s = 60.0;
  double imu_rate_hz = 20.0;
  double aiding_rate_hz = 2.0;  // altimeter and velocimeter
  double trn_period_s = 10.0;
  double trn_sigma_m = 5.0;
  bool altimeter = true;
  bool velocimeter = true;
  std::vector<std::pair<double, double>> trn_outliers;  // (from, to) times: fixes 500 m off
  bool trn_outliers_scattered = false;  // outliers 500 m off in turn East, North, West, South
  // An estimate that starts off and overconfident: this offset East [m] on
  // the drawn initial error, and the initial covariance scaled by this.
  double initial_offset_east_m = 0.0;
  double initial_covariance_scale = 1.0;
  std::pair<double, double> altimeter_dropout{-1.0, -1.0};
  // A gravity error in the truth that the filter's gravity model lacks: a
  // first-order Gauss-Markov process per axis (this sigma [m/s^2], the
  // filter's gravity_error_length_m), held over each IMU interval.
  double truth_gravity_error_sigma_mps2 = 0.0;
};

inline NavFilterConfig TestConfig(NavEstimator estimator = NavEstimator::kEkf) {
  NavFilterConfig c;
  c.estimator = estimator;
  c.gravity_noise_mps2 = 1e-7;
  c.gravity_error_sigma_mps2 = 0.0;  // the truth's gravity is the filter's
  c.map_sigma_m = 0.0;
  c.accel_bias_walk_mps2_rts = 1e-5;
  return c;
}

struct Outcome {
  Eigen::Matrix<double, 6, 1> error;  // estimate minus truth at the end (p, v)
  Eigen::Matrix<double, 6, 6> covariance;
  double nees = 0.0;
  std::vector<NavUpdateRecord> updates;
  Eigen::VectorXd state;
  std::vector<double> sigma_alt_t, sigma_alt;  // vertical 1-sigma over time
};

inline Outcome Fly(const Scenario& sc, uint64_t seed, const NavFilterConfig& cfg = TestConfig()) {
  const RngStreams streams(seed, 0);
  Rng rng_init = streams.Stream("init"), rng_imu = streams.Stream("imu"),
      rng_aid = streams.Stream("aiding"), rng_bias = streams.Stream("bias"),
      rng_grav = streams.Stream("gravity");
  ZeroGravity zero;
  const std::unique_ptr<GravityModel> point = MakeGravityModel("point-mass", 0);
  const GravityModel& g = sc.straight_line ? static_cast<const GravityModel&>(zero) : *point;
  const EllipsoidTerrain map;
  const std::unique_ptr<NavFilter> filter = MakeNavFilter(cfg, g, map);
  NavFilter& ekf = *filter;

  // Truth start.
  const Ellipsoid& E = Ellipsoid::Moon();
  const double lat = 0.1, lon = 0.41;
  Eigen::Vector3d p, v;
  const Eigen::Matrix3d R_ME = E.CalcRotationEnu(lat, lon);
  if (sc.straight_line) {
    p = E.CalcCartesian(Geodetic{lat, lon, 2000.0});
    v = R_ME * Eigen::Vector3d(50.0, 10.0, -5.0);
  } else {
    p = E.CalcCartesian(Geodetic{lat, lon, 100000.0});
    const double vc = std::sqrt(point->gm() / p.norm());
    v = R_ME * Eigen::Vector3d(vc, 0.0, 0.0) - MoonAngularVelocity().cross(p);
  }
  // Initial knowledge.
  const Eigen::Matrix<double, 6, 6> P0 =
      CalcInitialKnowledgeCovariance(cfg.initial_knowledge, p, v);
  const Eigen::Matrix<double, 6, 6> L0 = P0.llt().matrixL();
  Eigen::Matrix<double, 6, 1> n0;
  for (int k = 0; k < 6; ++k) n0[k] = rng_init.Normal();
  const Eigen::Matrix<double, 6, 1> e0 = L0 * n0;
  ekf.Initialize(0.0, p + e0.head<3>() + R_ME * Eigen::Vector3d(sc.initial_offset_east_m, 0, 0),
                 v + e0.tail<3>(), sc.initial_covariance_scale * P0);

  // Sensor errors drawn from the filter's priors.
  Eigen::Vector3d ba;
  for (int k = 0; k < 3; ++k) ba[k] = cfg.accel_bias_sigma_mps2 * rng_bias.Normal();
  const double b_alt = cfg.altimeter_bias_sigma_m * rng_bias.Normal();
  const double s_alt = cfg.altimeter_scale_sigma * rng_bias.Normal();
  Eigen::Vector3d b_vel, s_vel;
  for (int k = 0; k < 3; ++k) b_vel[k] = cfg.velocimeter_bias_sigma_mps * rng_bias.Normal();
  for (int k = 0; k < 3; ++k) s_vel[k] = cfg.velocimeter_scale_sigma * rng_bias.Normal();
  const double accel_density = 5e-4;  // m/s^2/sqrt(Hz)
  const double alt_sigma = 1.0, vel_sigma = 0.03;

  // A fixed attitude (a tilted body) and a small constant specific force.
  const Eigen::Matrix3d R_MB = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()) * R_ME;
  const Eigen::Vector3d f_M = R_ME * Eigen::Vector3d(0.0, 0.0, sc.straight_line ? 0.0 : 0.0);
  const Eigen::Vector3d w = MoonAngularVelocity();
  NavFilterConfig truth_gravity = cfg;
  truth_gravity.gravity_error_sigma_mps2 = sc.truth_gravity_error_sigma_mps2;
  Eigen::Vector3d dg = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) dg[k] = sc.truth_gravity_error_sigma_mps2 * rng_grav.Normal();
  auto accel = [&](const Eigen::Vector3d& pp, const Eigen::Vector3d& vv) -> Eigen::Vector3d {
    return g.CalcAcceleration(pp) + dg - 2.0 * w.cross(vv) - w.cross(w.cross(pp)) + f_M;
  };

  Outcome out;
  const double dt = 1.0 / sc.imu_rate_hz;
  const int steps = static_cast<int>(std::lround(sc.duration_s * sc.imu_rate_hz));
  const int aid_every = static_cast<int>(std::lround(sc.imu_rate_hz / sc.aiding_rate_hz));
  const int trn_every = static_cast<int>(std::lround(sc.trn_period_s * sc.imu_rate_hz));
  for (int i = 1; i <= steps; ++i) {
    // Truth: RK4 over the IMU interval.
    const Eigen::Vector3d k1p = v, k1v = accel(p, v);
    const Eigen::Vector3d k2p = v + 0.5 * dt * k1v, k2v = accel(p + 0.5 * dt * k1p, k2p);
    const Eigen::Vector3d k3p = v + 0.5 * dt * k2v, k3v = accel(p + 0.5 * dt * k2p, k3p);
    const Eigen::Vector3d k4p = v + dt * k3v, k4v = accel(p + dt * k3p, k4p);
    const navmodel::GravityErrorStep ge =
        navmodel::CalcGravityErrorStep(truth_gravity, v.norm(), dt);
    p += dt / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
    v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    for (int k = 0; k < 3; ++k) dg[k] = ge.phi * dg[k] + std::sqrt(ge.q) * rng_grav.Normal();
    for (int k = 0; k < 3; ++k) {
      ba[k] += cfg.accel_bias_walk_mps2_rts * std::sqrt(dt) * rng_bias.Normal();
    }
    const SimTime t = SimTime::FromSeconds(i * dt);
    const double ts = t.seconds();
    ImuMeasurement imu;
    imu.sensor = "imu";
    imu.t = t;
    imu.valid = true;
    imu.dt_s = dt;
    imu.R_MB = R_MB;
    imu.accel_sigma_mps2 = Eigen::Vector3d::Constant(accel_density / std::sqrt(dt));
    Eigen::Vector3d f_B = R_MB.transpose() * f_M + ba;
    for (int k = 0; k < 3; ++k) f_B[k] += imu.accel_sigma_mps2[k] * rng_imu.Normal();
    imu.f_B_mps2 = f_B;
    imu.dv_B_mps = f_B * dt;
    ekf.Process(imu);
    if (i % aid_every == 0 && sc.straight_line) {
      if (sc.altimeter) {
        AltimeterMeasurement alt;
        alt.sensor = "altimeter";
        alt.t = t;
        const Geodetic gp = E.CalcGeodetic(p);
        alt.dir_M = -E.CalcNormal(gp.lat_rad, gp.lon_rad);
        const bool dropped = ts >= sc.altimeter_dropout.first && ts <= sc.altimeter_dropout.second;
        alt.valid = !dropped;
        alt.range_m = dropped ? std::nan("")
                              : RangeToEllipsoid(p, alt.dir_M) * (1.0 + s_alt) + b_alt +
                                    alt_sigma * rng_aid.Normal();
        alt.sigma_m = alt_sigma;
        ekf.Process(alt);
        const Eigen::MatrixXd P = ekf.state_covariance();
        const Eigen::Vector3d up = -alt.dir_M;
        out.sigma_alt_t.push_back(ts);
        out.sigma_alt.push_back(std::sqrt(up.dot(P.block<3, 3>(0, 0) * up)));
      }
      if (sc.velocimeter) {
        VelocimeterMeasurement vel;
        vel.sensor = "velocimeter";
        vel.t = t;
        vel.valid = true;
        const Geodetic gp = E.CalcGeodetic(p);
        const Eigen::Vector3d v_enu = E.CalcRotationEnu(gp.lat_rad, gp.lon_rad).transpose() * v;
        vel.v_enu_mps = (Eigen::Vector3d::Ones() + s_vel).cwiseProduct(v_enu) + b_vel;
        for (int k = 0; k < 3; ++k) vel.v_enu_mps[k] += vel_sigma * rng_aid.Normal();
        vel.sigma_mps = Eigen::Vector3d::Constant(vel_sigma);
        ekf.Process(vel);
      }
    }
    if (i % trn_every == 0) {
      TrnFixMeasurement fix;
      fix.sensor = "nav_camera";
      fix.t = t;
      fix.valid = true;
      fix.p_BS_B = Eigen::Vector3d(0.5, 0.0, 1.0);
      fix.R_MS = R_MB;
      fix.p_MS_M = p + R_MB * fix.p_BS_B;
      for (int k = 0; k < 3; ++k) fix.p_MS_M[k] += sc.trn_sigma_m * rng_aid.Normal();
      for (const auto& [from, to] : sc.trn_outliers) {
        if (ts < from || ts > to) continue;
        const double turn = sc.trn_outliers_scattered ? 0.5 * kPi * (i / trn_every) : 0.0;
        fix.p_MS_M += R_ME * Eigen::Vector3d(500.0 * std::cos(turn), 500.0 * std::sin(turn), 0.0);
      }
      fix.cov_p_M = Eigen::Matrix3d::Identity() * (sc.trn_sigma_m * sc.trn_sigma_m);
      ekf.Process(fix);
    }
  }
  const NavEstimate e = ekf.CalcEstimate(steps * dt);
  out.error << e.p_MB_M - p, e.v_MB_M - v;
  out.covariance = e.covariance;
  out.nees = out.error.dot(e.covariance.ldlt().solve(out.error));
  out.updates = ekf.updates();
  out.state = ekf.state();
  return out;
}

// The sum of the NEES over `seeds` runs.
inline double SumNees(const Scenario& sc, int seeds, const NavFilterConfig& cfg) {
  double sum = 0.0;
  for (int s = 0; s < seeds; ++s) sum += Fly(sc, 100 + s, cfg).nees;
  return sum;
}

// Mean NEES over seeds in the two-sided 99 % chi-square band.
inline void ExpectConsistent(const Scenario& sc, int seeds,
                             const NavFilterConfig& cfg = TestConfig()) {
  const double sum = SumNees(sc, seeds, cfg);
  const double k = 6.0 * seeds;
  const double lo = testing::ChiSquareQuantile(k, -testing::kZ99);
  const double hi = testing::ChiSquareQuantile(k, testing::kZ99);
  EXPECT_GT(sum, lo) << "mean NEES " << sum / seeds << " (covariance too large)";
  EXPECT_LT(sum, hi) << "mean NEES " << sum / seeds << " (covariance too small)";
}

// Three TRN fixes 500 m off are refused by the gate, with the reason, and
// the estimate stays within its covariance.
inline void ExpectGatingRejectsTrnOutliers(const NavFilterConfig& cfg) {
  Scenario sc;
  sc.duration_s = 90.0;
  sc.trn_outliers = {{35.0, 65.0}};  // three fixes 500 m off
  const Outcome o = Fly(sc, 11, cfg);
  int rejected = 0;
  for (const NavUpdateRecord& u : o.updates) {
    if (u.type != "trn") continue;
    const bool outlier = u.t_s >= 35.0 && u.t_s <= 65.0;
    EXPECT_EQ(u.accepted, !outlier) << u.t_s << " NIS " << u.nis;
    if (outlier) {
      ++rejected;
      EXPECT_EQ(u.reason.rfind("gate: NIS", 0), 0u) << u.reason;
    }
  }
  EXPECT_EQ(rejected, 3);
  const Eigen::Matrix<double, 6, 1> sigma = o.covariance.diagonal().cwiseSqrt();
  for (int k = 0; k < 6; ++k) EXPECT_LT(std::abs(o.error[k]), 4.0 * sigma[k]) << k;
}

// An estimate 300 m off with a covariance a hundredth of its knowledge
// refuses the fixes at its gate; the third consecutive refusal, agreeing with
// the two before, resets the position to the fixes, and the fixes after it
// are taken. Without the reset (trn_reset_after 0) every fix is refused.
// Refused fixes that disagree with one another (outliers scattered around
// the truth) never reset it.
inline void ExpectResetToTheTrnFixes(NavFilterConfig cfg) {
  Scenario sc;
  sc.duration_s = 60.0;
  sc.trn_period_s = 5.0;
  sc.initial_offset_east_m = 300.0;
  sc.initial_covariance_scale = 1e-4;
  cfg.trn_reset_after = 3;
  const Outcome o = Fly(sc, 21, cfg);
  int refused = 0, accepted = 0, resets = 0;
  double reset_t = -1.0;
  for (const NavUpdateRecord& u : o.updates) {
    if (u.type == "reset") {
      ++resets;
      reset_t = u.t_s;
      EXPECT_NE(u.reason.find("3 consecutive refused"), std::string::npos) << u.reason;
      EXPECT_NEAR(u.innovation.norm(), 300.0, 60.0);
    }
    if (u.type != "trn") continue;
    if (resets == 0) {
      EXPECT_FALSE(u.accepted) << u.t_s;
      EXPECT_EQ(u.reason.rfind("gate: NIS", 0), 0u) << u.reason;
      ++refused;
    } else {
      EXPECT_TRUE(u.accepted) << u.t_s << " " << u.reason;
      accepted += u.accepted;
    }
  }
  EXPECT_EQ(resets, 1);
  EXPECT_EQ(refused, 3);
  EXPECT_NEAR(reset_t, 15.0, 0.06);
  EXPECT_EQ(accepted, 9);
  EXPECT_LT(o.error.head<3>().norm(), 15.0);
  // No reset: every fix refused, the estimate still 300 m off.
  cfg.trn_reset_after = 0;
  const Outcome off = Fly(sc, 21, cfg);
  int taken = 0;
  for (const NavUpdateRecord& u : off.updates) taken += u.type == "trn" && u.accepted;
  EXPECT_EQ(taken, 0);
  EXPECT_GT(off.error.head<3>().norm(), 200.0);
  // Scattered refusals: no reset.
  cfg.trn_reset_after = 3;
  sc.trn_outliers = {{0.0, 60.0}};
  sc.trn_outliers_scattered = true;
  const Outcome scattered = Fly(sc, 21, cfg);
  for (const NavUpdateRecord& u : scattered.updates) EXPECT_NE(u.type, "reset") << u.t_s;
}

// Without fixes or velocimeter, an altimeter dropout grows the vertical
// sigma, which shrinks again when the altimeter returns.
inline void ExpectCovarianceGrowsDuringAltimeterDropout(const NavFilterConfig& cfg) {
  Scenario sc;
  sc.velocimeter = false;
  sc.trn_period_s = 1000.0;  // no fixes: the altimeter alone holds the vertical
  sc.duration_s = 60.0;
  sc.altimeter_dropout = {20.0, 40.0};
  const Outcome o = Fly(sc, 5, cfg);
  double at_start = 0, at_end = 0, after = 0;
  for (size_t i = 0; i < o.sigma_alt_t.size(); ++i) {
    if (std::abs(o.sigma_alt_t[i] - 20.0) < 1e-6) at_start = o.sigma_alt[i];
    if (std::abs(o.sigma_alt_t[i] - 40.0) < 1e-6) at_end = o.sigma_alt[i];
    if (std::abs(o.sigma_alt_t[i] - 45.0) < 1e-6) after = o.sigma_alt[i];
  }
  EXPECT_GT(at_end, 1.1 * at_start) << at_start << " -> " << at_end;
  EXPECT_LT(after, at_end);
  long invalid = 0;
  for (const NavUpdateRecord& u : o.updates) invalid += u.type == "altimeter" && u.dim == 0;
  EXPECT_EQ(invalid, 41);  // 20 s at 2 Hz, both ends included
  const Eigen::Matrix<double, 6, 1> sigma = o.covariance.diagonal().cwiseSqrt();
  for (int k = 0; k < 6; ++k) EXPECT_LT(std::abs(o.error[k]), 4.0 * sigma[k]) << k;
}

// A Kepler arc under a truth gravity error the filter's model lacks, with
// the TRN fixes sparse: with the Gauss-Markov gravity error state matching
// it, the NEES over seeds is in band; without the state the filter is
// overconfident.
inline void ExpectGravityErrorStateConsistent(NavFilterConfig cfg, int seeds) {
  Scenario sc;
  sc.straight_line = false;
  sc.duration_s = 600.0;
  sc.imu_rate_hz = 5.0;
  sc.trn_period_s = 120.0;
  sc.trn_sigma_m = 20.0;
  sc.truth_gravity_error_sigma_mps2 = 2.0e-3;
  cfg.gravity_error_sigma_mps2 = sc.truth_gravity_error_sigma_mps2;
  cfg.gravity_error_length_m = 2.0e5;
  ExpectConsistent(sc, seeds, cfg);
  NavFilterConfig without = cfg;
  without.gravity_error_sigma_mps2 = 0.0;
  const double hi = testing::ChiSquareQuantile(6.0 * seeds, testing::kZ99);
  EXPECT_GT(SumNees(sc, seeds, without), hi) << "without the state the filter is not overconfident";
}

}  // namespace trnsim::navtest

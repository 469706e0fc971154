#include "nav/nav_filter.h"

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

#include "core/output.h"

namespace trnsim {

std::string NavEstimatorToString(NavEstimator estimator) {
  return estimator == NavEstimator::kEkf ? "ekf" : "smoother";
}

bool StringToNavEstimator(std::string_view name, NavEstimator* estimator) {
  if (name == "ekf") {
    *estimator = NavEstimator::kEkf;
    return true;
  }
  if (name == "smoother") {
    *estimator = NavEstimator::kSmoother;
    return true;
  }
  return false;
}

Eigen::Matrix<double, 6, 6> CalcInitialKnowledgeCovariance(const InitialKnowledgeConfig& k,
                                                           const Eigen::Vector3d& p_MB_M,
                                                           const Eigen::Vector3d& v_MB_M) {
  const Eigen::Vector3d r = p_MB_M.normalized();
  Eigen::Vector3d c = p_MB_M.cross(v_MB_M);
  c = c.norm() > 0 ? Eigen::Vector3d(c.normalized()) : Eigen::Vector3d(r.unitOrthogonal());
  const Eigen::Vector3d a = c.cross(r);
  Eigen::Matrix3d R;  // columns: radial, along-track, cross-track, in M
  R << r, a, c;
  const Eigen::Vector3d s2(k.radial_m * k.radial_m, k.along_track_m * k.along_track_m,
                           k.cross_track_m * k.cross_track_m);
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();
  P.topLeftCorner<3, 3>() = R * s2.asDiagonal() * R.transpose();
  P.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * (k.velocity_mps * k.velocity_mps);
  return P;
}

NavFilterConfig LoadNavFilterConfig(const ConfigNode& nav) {
  NavFilterConfig c;
  std::string est = NavEstimatorToString(c.estimator);
  nav.Read("estimator", &est);
  if (!StringToNavEstimator(est, &c.estimator)) {
    nav.Fail("estimator", "unknown estimator '" + est + "' (ekf, smoother)");
  }
  {
    // Default: the EKF beside the smoother, nothing beside the EKF.
    std::string base = c.estimator == NavEstimator::kSmoother ? "ekf" : "none";
    nav.Read("baseline", &base);
    NavEstimator b = NavEstimator::kEkf;
    if (base != "none") {
      if (!StringToNavEstimator(base, &b)) {
        nav.Fail("baseline", "unknown baseline '" + base + "' (ekf, smoother, none)");
      }
      if (b == c.estimator) {
        nav.Fail("baseline", "the baseline must be another estimator than '" + est + "' (or none)");
      }
      c.baseline = b;
    }
  }
  {
    const ConfigNode k = nav.Child("smoother");
    SmootherConfig& sm = c.smoother;
    k.Read("keyframe_rate_hz", &sm.keyframe_rate_hz);
    k.CheckRange("keyframe_rate_hz", sm.keyframe_rate_hz, 1.0, 50.0);
    k.Read("window_keyframes", &sm.window_keyframes);
    k.CheckRange("window_keyframes", sm.window_keyframes, 2, 200);
    k.Read("coast_keyframe_period_s", &sm.coast_keyframe_period_s);
    k.CheckRange("coast_keyframe_period_s", sm.coast_keyframe_period_s, 1.0, 600.0);
    k.Read("huber_sigma", &sm.huber_sigma);
    k.CheckRange("huber_sigma", sm.huber_sigma, 0.0, 1.0e3, true);
    k.Read("max_iterations", &sm.max_iterations);
    k.CheckRange("max_iterations", sm.max_iterations, 1, 100);
    k.Finish();
  }
  {
    const ConfigNode k = nav.Child("initial_knowledge");
    InitialKnowledgeConfig& ik = c.initial_knowledge;
    k.Read("along_track_m", &ik.along_track_m);
    k.Read("cross_track_m", &ik.cross_track_m);
    k.Read("radial_m", &ik.radial_m);
    k.Read("velocity_mps", &ik.velocity_mps);
    k.CheckRange("along_track_m", ik.along_track_m, 0.0, 1.0e6, true);
    k.CheckRange("cross_track_m", ik.cross_track_m, 0.0, 1.0e6, true);
    k.CheckRange("radial_m", ik.radial_m, 0.0, 1.0e6, true);
    k.CheckRange("velocity_mps", ik.velocity_mps, 0.0, 1.0e3, true);
    k.Finish();
  }
  nav.Read("gravity_degree", &c.gravity_degree);
  nav.CheckRange("gravity_degree", c.gravity_degree, 0, 1000);
  struct Sigma {
    const char* key;
    double* value;
    double hi;
  };
  for (const Sigma& s :
       {Sigma{"gravity_error_sigma_mps2", &c.gravity_error_sigma_mps2, 1.0},
        Sigma{"gravity_noise_mps2", &c.gravity_noise_mps2, 1.0},
        Sigma{"accel_bias_sigma_mps2", &c.accel_bias_sigma_mps2, 1.0},
        Sigma{"accel_bias_walk_mps2_rts", &c.accel_bias_walk_mps2_rts, 1.0},
        Sigma{"altimeter_bias_sigma_m", &c.altimeter_bias_sigma_m, 1.0e4},
        Sigma{"altimeter_scale_sigma", &c.altimeter_scale_sigma, 1.0},
        Sigma{"velocimeter_bias_sigma_mps", &c.velocimeter_bias_sigma_mps, 1.0e3},
        Sigma{"velocimeter_scale_sigma", &c.velocimeter_scale_sigma, 1.0},
        Sigma{"velocimeter_bias_walk_mps_rts", &c.velocimeter_bias_walk_mps_rts, 1.0e3},
        Sigma{"map_sigma_m", &c.map_sigma_m, 1.0e4}}) {
    nav.Read(s.key, s.value);
    nav.CheckRange(s.key, *s.value, 0.0, s.hi);
  }
  nav.Read("gravity_error_length_m", &c.gravity_error_length_m);
  nav.CheckRange("gravity_error_length_m", c.gravity_error_length_m, 1.0, 1.0e8);
  const bool smoother =
      c.estimator == NavEstimator::kSmoother || c.baseline == NavEstimator::kSmoother;
  if (smoother && !(c.accel_bias_walk_mps2_rts > 0.0)) {
    nav.Fail("accel_bias_walk_mps2_rts",
             "must be > 0 for the smoother (it links the keyframes' accelerometer biases)");
  }
  nav.Read("altimeter_terrain_slope", &c.altimeter_terrain_slope);
  nav.Read("gate_probability", &c.gate_probability);
  nav.CheckRange("gate_probability", c.gate_probability, 0.5, 1.0, false, true);
  nav.Read("trn_reset_after", &c.trn_reset_after);
  nav.CheckRange("trn_reset_after", c.trn_reset_after, 0, 100);
  return c;
}

std::string FormatNavFilterConfig(const NavFilterConfig& c) {
  const InitialKnowledgeConfig& k = c.initial_knowledge;
  return fmt::format(
      "estimator: {}, baseline: {}, initial_knowledge: {{along_track_m: {}, cross_track_m: {}, "
      "radial_m: {}, "
      "velocity_mps: {}}}, gravity_degree: {}, gravity_error_sigma_mps2: {}, "
      "gravity_error_length_m: {}, gravity_noise_mps2: {}, accel_bias_sigma_mps2: {}, "
      "accel_bias_walk_mps2_rts: {}, altimeter_bias_sigma_m: {}, altimeter_scale_sigma: {}, "
      "velocimeter_bias_sigma_mps: {}, velocimeter_scale_sigma: {}, "
      "velocimeter_bias_walk_mps_rts: {}, map_sigma_m: {}, altimeter_terrain_slope: {}, "
      "gate_probability: {}, trn_reset_after: {}, smoother: {{keyframe_rate_hz: {}, "
      "window_keyframes: {}, "
      "coast_keyframe_period_s: {}, huber_sigma: {}, max_iterations: {}}}",
      NavEstimatorToString(c.estimator),
      c.baseline ? NavEstimatorToString(*c.baseline) : std::string("none"),
      FormatDouble(k.along_track_m), FormatDouble(k.cross_track_m), FormatDouble(k.radial_m),
      FormatDouble(k.velocity_mps), c.gravity_degree, FormatDouble(c.gravity_error_sigma_mps2),
      FormatDouble(c.gravity_error_length_m), FormatDouble(c.gravity_noise_mps2),
      FormatDouble(c.accel_bias_sigma_mps2), FormatDouble(c.accel_bias_walk_mps2_rts),
      FormatDouble(c.altimeter_bias_sigma_m), FormatDouble(c.altimeter_scale_sigma),
      FormatDouble(c.velocimeter_bias_sigma_mps), FormatDouble(c.velocimeter_scale_sigma),
      FormatDouble(c.velocimeter_bias_walk_mps_rts), FormatDouble(c.map_sigma_m),
      c.altimeter_terrain_slope ? "true" : "false", FormatDouble(c.gate_probability),
      c.trn_reset_after, FormatDouble(c.smoother.keyframe_rate_hz), c.smoother.window_keyframes,
      FormatDouble(c.smoother.coast_keyframe_period_s), FormatDouble(c.smoother.huber_sigma),
      c.smoother.max_iterations);
}

std::map<std::string, NisSummary> SummarizeNis(const std::vector<NavUpdateRecord>& updates) {
  struct Sum {
    long n = 0;
    long dof = 0;
    double nis = 0.0;
  };
  std::map<std::string, Sum> sums;
  for (const NavUpdateRecord& u : updates) {
    if (!u.accepted || u.dim <= 0 || !std::isfinite(u.nis)) continue;
    Sum& s = sums[u.type];
    ++s.n;
    s.dof += u.dim;
    s.nis += u.nis;
  }
  std::map<std::string, NisSummary> out;
  for (const auto& [type, s] : sums) {
    NisSummary& r = out[type];
    r.count = s.n;
    r.dof_per_update = static_cast<double>(s.dof) / static_cast<double>(s.n);
    r.mean = s.nis / static_cast<double>(s.n);
    const int dof = static_cast<int>(std::min<long>(s.dof, 1'000'000'000L));
    r.band_lo = CalcChiSquareQuantile(dof, 0.025) / static_cast<double>(s.n);
    r.band_hi = CalcChiSquareQuantile(dof, 0.975) / static_cast<double>(s.n);
  }
  return out;
}

std::map<std::string, NavUpdateCounts> NavFilter::CountUpdates() const {
  std::map<std::string, NavUpdateCounts> counts;
  for (const NavUpdateRecord& u : updates()) {
    NavUpdateCounts& c = counts[u.type];
    if (u.accepted) {
      ++c.accepted;
    } else if (u.dim == 0) {
      ++c.invalid;
    } else {
      ++c.rejected;
    }
  }
  return counts;
}

double CalcChiSquareQuantile(int dof, double probability) {
  // Standard-normal quantile by bisection on the upper tail.
  auto z_of = [](double p) {
    double lo = -40.0, hi = 40.0;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return 0.5 * (lo + hi);
  };
  if (dof == 1) {
    const double z = z_of(0.5 * (1.0 + probability));
    return z * z;
  }
  if (dof == 2) return -2.0 * std::log(1.0 - probability);
  if (dof == 3) {
    // CDF of chi-square(3): erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2), by bisection.
    double lo = 0.0, hi = 200.0;
    for (int i = 0; i < 200; ++i) {
      const double x = 0.5 * (lo + hi);
      const double cdf = std::erf(std::sqrt(0.5 * x)) -
                         std::sqrt(2.0 * x / 3.14159265358979323846) * std::exp(-0.5 * x);
      if (cdf < probability) {
        lo = x;
      } else {
        hi = x;
      }
    }
    return 0.5 * (lo + hi);
  }
  const double k = dof;
  const double z = z_of(probability);
  const double h = 2.0 / (9.0 * k);
  const double c = 1.0 - h + z * std::sqrt(h);
  return k * c * c * c;
}

}  // namespace trnsim

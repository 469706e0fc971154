#include "nav/nav_models.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "env/moon.h"

namespace trnsim::navmodel {

void PropagateCovariance(const KinMatrix& Phi, const KinMatrix& Q_kin, StateMatrix* P) {
  constexpr int kCal = kN - kKin;
  const KinMatrix Pkk = Phi * P->topLeftCorner<kKin, kKin>() * Phi.transpose() + Q_kin;
  const Eigen::Matrix<double, kKin, kCal> Pkc = Phi * P->topRightCorner<kKin, kCal>();
  P->topLeftCorner<kKin, kKin>() = 0.5 * (Pkk + Pkk.transpose());
  P->topRightCorner<kKin, kCal>() = Pkc;
  P->bottomLeftCorner<kCal, kKin>() = Pkc.transpose();
}

GravityErrorStep CalcGravityErrorStep(const NavFilterConfig& config, double speed_mps, double h_s) {
  GravityErrorStep g;
  const double sigma = config.gravity_error_sigma_mps2;
  if (!(sigma > 0.0)) return g;
  const double a = std::abs(speed_mps) * h_s / config.gravity_error_length_m;
  g.phi = std::exp(-a);
  g.q = sigma * sigma * -std::expm1(-2.0 * a);
  return g;
}

std::string CalcRangeToMap(const TerrainSource& map, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& d, double baseline_e_m, double baseline_n_m,
                           double* range_m, Eigen::Vector3d* normal_M, double* roughness_m) {
  const Ellipsoid& E = Ellipsoid::Moon();
  const Geodetic g0 = E.CalcGeodetic(p);
  const Eigen::Vector3d up = E.CalcNormal(g0.lat_rad, g0.lon_rad);
  if (-d.dot(up) < 0.05) return "beam does not point down";
  const double res = map.resolution_m();
  struct Plane {
    Eigen::Vector3d n_M;
    double mean = 0.0;  // the plane's height at the centre
    double rough = 0.0;
    bool ok = false;
  };
  // Weighted least-squares plane through the (2k + 1)^2 grid of heights at
  // multiples of be / 2 East and bn / 2 North out to +-2 baselines, each
  // weighted by a unit Gaussian of the baseline (k = 4), or through the 3 x 3
  // grid at 0 and +-baseline unweighted (k = 1). The grid is symmetric, so the
  // mean and the two slopes separate. The weighted residuals' RMS is the
  // terrain the plane leaves out.
  auto plane_at = [&](const Geodetic& g, double be, double bn, int k) {
    Plane pl;
    const double r_lat = E.CalcSurfaceRadius(g.lat_rad);
    const double step = k == 1 ? 1.0 : 0.5;  // in baselines
    const double dlat = step * bn / r_lat;
    const double dlon = step * be / (r_lat * std::max(std::cos(g.lat_rad), 1e-6));
    const int n = 2 * k + 1;
    std::vector<double> h(static_cast<size_t>(n) * n), w1(n);
    for (int a = -k; a <= k; ++a) {
      const double u = a * step;
      w1[a + k] = k == 1 ? 1.0 : std::exp(-0.5 * u * u);
    }
    double sw = 0.0, swh = 0.0, swe = 0.0, swn = 0.0, swee = 0.0, swnn = 0.0;
    for (int a = -k; a <= k; ++a) {    // East
      for (int c = -k; c <= k; ++c) {  // North
        const double v = map.CalcHeight(g.lat_rad + c * dlat, g.lon_rad + a * dlon);
        if (!std::isfinite(v)) return pl;
        h[static_cast<size_t>(a + k) * n + (c + k)] = v;
        const double w = w1[a + k] * w1[c + k];
        const double xe = a * step * be, xn = c * step * bn;
        sw += w;
        swh += w * v;
        swe += w * xe * v;
        swn += w * xn * v;
        swee += w * xe * xe;
        swnn += w * xn * xn;
      }
    }
    const double mean = swh / sw, ge = swe / swee, gn = swn / swnn;
    double ss = 0.0;
    for (int a = -k; a <= k; ++a) {
      for (int c = -k; c <= k; ++c) {
        const double w = w1[a + k] * w1[c + k];
        const double r = h[static_cast<size_t>(a + k) * n + (c + k)] -
                         (mean + ge * a * step * be + gn * c * step * bn);
        ss += w * r * r;
      }
    }
    const Eigen::Vector3d n_enu = Eigen::Vector3d(-ge, -gn, 1.0).normalized();
    pl.n_M = E.CalcRotationEnu(g.lat_rad, g.lon_rad) * n_enu;
    pl.mean = mean;
    // Three parameters fitted: the unweighted grid's 9 - 3 degrees of
    // freedom; the weighted one's effective count (sum w)^2 / sum w^2 less 3.
    double sw2 = 0.0;
    for (int a = -k; a <= k; ++a) {
      for (int c = -k; c <= k; ++c) sw2 += std::pow(w1[a + k] * w1[c + k], 2);
    }
    const double dof = std::max(1.0, sw * sw / sw2 - 3.0);
    pl.rough = std::sqrt(ss / sw * (sw * sw / sw2) / dof);
    pl.ok = true;
    return pl;
  };
  // March along the beam to the map, each step along the local plane (two
  // posts' baseline), then the plane of the uncertainty at the point met.
  double s = 0.0;
  Geodetic g;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d q = p + s * d;
    g = E.CalcGeodetic(q);
    const double hm = map.CalcHeight(g.lat_rad, g.lon_rad);
    if (!std::isfinite(hm)) return "beam leaves the onboard map";
    const double above = g.alt_m - hm;
    if (std::abs(above) < 1e-3) break;
    const Plane local = plane_at(g, 2.0 * res, 2.0 * res, 1);
    if (!local.ok) return "beam leaves the onboard map";
    s += above / std::max(-d.dot(local.n_M), 0.05);
  }
  if (!(s > 0.0)) return "estimated position below the onboard map";
  const Plane pl = plane_at(g, std::max(baseline_e_m, res), std::max(baseline_n_m, res), 4);
  if (!pl.ok) return "beam leaves the onboard map";
  // The range to the plane (its height at the point met, not the map's).
  const double hm = map.CalcHeight(g.lat_rad, g.lon_rad);
  s += (hm - pl.mean) / std::max(-d.dot(pl.n_M), 0.05);
  if (!(s > 0.0)) return "estimated position below the onboard map";
  *range_m = s;
  *normal_M = pl.n_M;
  if (roughness_m) *roughness_m = pl.rough;
  return "";
}

Linearization<1> LinearizeAltimeter(const NavFilterConfig& config, const TerrainSource& map,
                                    const StateVector& x, const Eigen::Matrix3d& P_pos,
                                    double dt_since_last_s, const AltimeterMeasurement& m) {
  Linearization<1> out;
  const Eigen::Vector3d d = m.dir_M.normalized();
  double r = 0.0;
  Eigen::Vector3d n;
  // The plane is fitted over the horizontal 1-sigmas of the estimate: with a
  // position known to hundreds of metres the terrain's small-scale slopes say
  // nothing about where the vehicle is, and their heights enter as noise.
  const Ellipsoid& E = Ellipsoid::Moon();
  const Geodetic g = E.CalcGeodetic(x.segment<3>(kP));
  const Eigen::Matrix3d R_ME = E.CalcRotationEnu(g.lat_rad, g.lon_rad);
  const Eigen::Matrix3d P_enu = R_ME.transpose() * P_pos * R_ME;
  const double sigma_e = std::sqrt(std::max(P_enu(0, 0), 0.0));
  const double sigma_n = std::sqrt(std::max(P_enu(1, 1), 0.0));
  double rough = 0.0;
  out.why = CalcRangeToMap(map, x.segment<3>(kP), d, sigma_e, sigma_n, &r, &n, &rough);
  if (!out.why.empty()) return out;
  const double scale = 1.0 + x[kSalt];
  const double predicted = r * scale + x[kBalt];
  // The plane's normal (terrain-relative: the slopes tell the horizontal
  // position), or the local vertical with the slopes' height change over the
  // horizontal uncertainty as noise (no horizontal information from one
  // range, so no false lock on a terrain feature).
  const Eigen::Vector3d up = R_ME.col(2);
  const Eigen::Vector3d n_enu = R_ME.transpose() * n;
  const Eigen::Vector3d nh = config.altimeter_terrain_slope ? n : up;
  const double nd = nh.dot(d);
  out.H.block<1, 3>(0, kP) = -scale * nh.transpose() / nd;
  out.H(0, kBalt) = 1.0;
  out.H(0, kSalt) = r;
  // The residual terrain error repeats from one sample to the next while the
  // ground track moves less than the horizontal uncertainty between them:
  // count it once per such stretch (its variance times the samples in it).
  const Eigen::Vector3d v_enu = R_ME.transpose() * x.segment<3>(kV);
  const double moved = v_enu.head<2>().norm() * dt_since_last_s;
  const double repeats = std::clamp(std::max(sigma_e, sigma_n) / std::max(moved, 1e-3), 1.0, 100.0);
  double var_h = config.map_sigma_m * config.map_sigma_m + repeats * rough * rough;
  if (!config.altimeter_terrain_slope && n_enu.z() > 0.0) {
    const double se = n_enu.x() / n_enu.z() * sigma_e, sn = n_enu.y() / n_enu.z() * sigma_n;
    var_h += se * se + sn * sn;
  }
  out.R(0, 0) = m.sigma_m * m.sigma_m + var_h / (nd * nd);
  out.y(0) = m.range_m - predicted;
  return out;
}

std::string DescribeUnusable(const AltimeterMeasurement& m) {
  return m.valid && std::isfinite(m.range_m) ? "" : "invalid";
}

std::string DescribeUnusable(const VelocimeterMeasurement& m) {
  return m.valid && m.v_enu_mps.allFinite() ? "" : "invalid";
}

std::string DescribeUnusable(const TrnFixMeasurement& m) {
  if (!m.valid || !m.p_MS_M.allFinite()) return m.reason.empty() ? "invalid" : m.reason;
  if (!m.cov_p_M.allFinite()) return "fix without a covariance";
  return "";
}

Linearization<3> LinearizeVelocimeter(const StateVector& x, const VelocimeterMeasurement& m) {
  Linearization<3> out;
  const Ellipsoid& E = Ellipsoid::Moon();
  const Geodetic g = E.CalcGeodetic(x.segment<3>(kP));
  const Eigen::Matrix3d R_ME = E.CalcRotationEnu(g.lat_rad, g.lon_rad);
  const Eigen::Vector3d v_enu = R_ME.transpose() * x.segment<3>(kV);
  const Eigen::Vector3d scale = Eigen::Vector3d::Ones() + x.segment<3>(kSvel);
  const Eigen::Vector3d predicted = scale.cwiseProduct(v_enu) + x.segment<3>(kBvel);
  out.H.block<3, 3>(0, kV) = scale.asDiagonal() * R_ME.transpose();
  out.H.block<3, 3>(0, kBvel).setIdentity();
  out.H.block<3, 3>(0, kSvel) = v_enu.asDiagonal();
  out.R = m.sigma_mps.cwiseAbs2().asDiagonal();
  out.y = m.v_enu_mps - predicted;
  return out;
}

Linearization<3> LinearizeTrnFix(const StateVector& x, const Eigen::Matrix3d& R_MB,
                                 const TrnFixMeasurement& m) {
  Linearization<3> out;
  // The vehicle position from the camera's, with the lever arm on the last
  // known attitude.
  const Eigen::Vector3d z = m.p_MS_M - R_MB * m.p_BS_B;
  out.H.block<3, 3>(0, kP).setIdentity();
  out.R = 0.5 * (m.cov_p_M + m.cov_p_M.transpose());
  out.y = z - x.segment<3>(kP);
  return out;
}

}  // namespace trnsim::navmodel

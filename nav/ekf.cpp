#include "nav/ekf.h"

#include <fmt/format.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <variant>

#include "core/frames.h"
#include "env/moon.h"

namespace trnsim {
namespace {

constexpr double kMaxStep_s = 1.0;

}  // namespace

Ekf::Ekf(const NavFilterConfig& config, const GravityModel& onboard_gravity,
         const TerrainSource& onboard_map)
    : config_(config), gravity_(onboard_gravity), map_(onboard_map) {
  gates_[0] = 0.0;
  for (int k = 1; k <= 3; ++k) gates_[k] = CalcChiSquareQuantile(k, config_.gate_probability);
  auto prior = [this](int i, int n, double sigma) {
    P_.block(i, i, n, n) = Eigen::MatrixXd::Identity(n, n) * (sigma * sigma);
  };
  prior(kBa, 3, config_.accel_bias_sigma_mps2);
  prior(kBalt, 1, config_.altimeter_bias_sigma_m);
  prior(kSalt, 1, config_.altimeter_scale_sigma);
  prior(kBvel, 3, config_.velocimeter_bias_sigma_mps);
  prior(kSvel, 3, config_.velocimeter_scale_sigma);
}

void Ekf::Initialize(double t_s, const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& v_MB_M,
                     const Eigen::Matrix<double, 6, 6>& covariance) {
  if (initialized_ && t_s > t_) PropagateTo(t_s);
  t_ = t_s;
  x_.segment<3>(kP) = p_MB_M;
  x_.segment<3>(kV) = v_MB_M;
  P_.topRows<6>().setZero();
  P_.leftCols<6>().setZero();
  P_.topLeftCorner<6, 6>() = 0.5 * (covariance + covariance.transpose());
  initialized_ = true;
}

Ekf::Held Ekf::HeldForce(double t_s) const {
  Held h;
  if (imu_dt_ > 0.0 && t_s - imu_t_ <= 2.5 * imu_dt_) {
    h.f_B = f_B_;
    h.imu = true;
  }
  return h;
}

void Ekf::Propagate(double t_to_s, const Held& held, StateVector* x, StateMatrix* P) const {
  static const Eigen::Vector3d w = MoonAngularVelocity();
  static const Eigen::Matrix3d W = Skew(w);
  double t = t_;
  const Eigen::Vector3d ba = x->segment<3>(kBa);
  const Eigen::Vector3d f_M =
      held.imu ? Eigen::Vector3d(R_MB_ * (held.f_B - ba)) : Eigen::Vector3d::Zero();
  auto accel = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& v) -> Eigen::Vector3d {
    return gravity_.CalcAcceleration(p) - 2.0 * w.cross(v) - w.cross(w.cross(p)) + f_M;
  };
  // Continuous process-noise densities [(m/s^2)^2 s] on the velocity, in M.
  Eigen::Matrix3d q_v =
      Eigen::Matrix3d::Identity() * (config_.gravity_noise_mps2 * config_.gravity_noise_mps2 * 1.0);
  if (held.imu) {
    q_v += R_MB_ * accel_density_.cwiseAbs2().asDiagonal() * R_MB_.transpose();
  }
  const double q_ba = config_.accel_bias_walk_mps2_rts * config_.accel_bias_walk_mps2_rts;
  const double q_bv = config_.velocimeter_bias_walk_mps_rts * config_.velocimeter_bias_walk_mps_rts;
  while (t < t_to_s) {
    const double h = std::min(kMaxStep_s, t_to_s - t);
    Eigen::Vector3d p = x->segment<3>(kP);
    Eigen::Vector3d v = x->segment<3>(kV);
    // Transition matrix at the start of the step.
    const double r = p.norm();
    const Eigen::Vector3d u = p / r;
    const Eigen::Matrix3d G =
        gravity_.gm() / (r * r * r) * (3.0 * u * u.transpose() - Eigen::Matrix3d::Identity());
    StateMatrix F = StateMatrix::Zero();
    F.block<3, 3>(kP, kV).setIdentity();
    F.block<3, 3>(kV, kP) = G - W * W;
    F.block<3, 3>(kV, kV) = -2.0 * W;
    if (held.imu) F.block<3, 3>(kV, kBa) = -R_MB_;
    const StateMatrix Fh = F * h;
    const StateMatrix Phi = StateMatrix::Identity() + Fh + 0.5 * Fh * Fh;
    // RK4 on (p, v).
    const Eigen::Vector3d k1p = v, k1v = accel(p, v);
    const Eigen::Vector3d k2p = v + 0.5 * h * k1v, k2v = accel(p + 0.5 * h * k1p, k2p);
    const Eigen::Vector3d k3p = v + 0.5 * h * k2v, k3v = accel(p + 0.5 * h * k2p, k3p);
    const Eigen::Vector3d k4p = v + h * k3v, k4v = accel(p + h * k3p, k4p);
    p += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
    v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    x->segment<3>(kP) = p;
    x->segment<3>(kV) = v;
    // Covariance.
    StateMatrix Q = StateMatrix::Zero();
    Q.block<3, 3>(kP, kP) = q_v * (h * h * h / 3.0);
    Q.block<3, 3>(kP, kV) = q_v * (h * h / 2.0);
    Q.block<3, 3>(kV, kP) = q_v * (h * h / 2.0);
    Q.block<3, 3>(kV, kV) = q_v * h;
    Q.block<3, 3>(kBa, kBa) = Eigen::Matrix3d::Identity() * (q_ba * h);
    Q.block<3, 3>(kBvel, kBvel) = Eigen::Matrix3d::Identity() * (q_bv * h);
    StateMatrix Pn = Phi * (*P) * Phi.transpose() + Q;
    *P = 0.5 * (Pn + Pn.transpose());
    t += h;
  }
}

void Ekf::PropagateTo(double t_s) {
  if (!(t_s > t_)) return;
  Propagate(t_s, HeldForce(t_s), &x_, &P_);
  t_ = t_s;
}

void Ekf::Process(const Measurement& measurement) {
  std::visit(
      [this](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, ImuMeasurement>) {
          ProcessImu(m);
        } else if constexpr (std::is_same_v<T, AltimeterMeasurement>) {
          ProcessAltimeter(m);
        } else if constexpr (std::is_same_v<T, VelocimeterMeasurement>) {
          ProcessVelocimeter(m);
        } else if constexpr (std::is_same_v<T, TrnFixMeasurement>) {
          ProcessTrnFix(m);
        }
      },
      measurement);
}

void Ekf::ProcessImu(const ImuMeasurement& m) {
  R_MB_ = m.R_MB;
  have_attitude_ = true;
  if (!m.valid || !initialized_) return;
  const double t = m.t.seconds();
  const double dt = m.dt_s;
  const Eigen::Vector3d f_B = dt > 0.0 ? Eigen::Vector3d(m.dv_B_mps / dt) : m.f_B_mps2;
  // The part of the interval before the filter's time was already
  // propagated (with the held force); a gap before the interval coasts.
  if (t - dt > t_) {
    Propagate(t - dt, Held{}, &x_, &P_);
    t_ = t - dt;
  }
  accel_density_ = m.accel_sigma_mps2 * std::sqrt(std::max(dt, 0.0));
  f_B_ = f_B;
  imu_dt_ = dt;
  imu_t_ = t;
  Held held;
  held.f_B = f_B;
  held.imu = true;
  if (t > t_) {
    Propagate(t, held, &x_, &P_);
    t_ = t;
  }
}

NavEstimate Ekf::CalcEstimate(double t_s) {
  NavEstimate e;
  e.t_s = t_s;
  if (!initialized_) return e;
  StateVector x = x_;
  StateMatrix P = P_;
  if (t_s > t_) {
    const Held held = HeldForce(t_s);
    if (held.imu) {
      Propagate(t_s, held, &x, &P);
    } else {
      PropagateTo(t_s);
      x = x_;
      P = P_;
    }
  }
  e.p_MB_M = x.segment<3>(kP);
  e.v_MB_M = x.segment<3>(kV);
  e.covariance = P.topLeftCorner<6, 6>();
  e.valid = true;
  return e;
}

void Ekf::RecordInvalid(const char* type, const MeasurementHeader& h, const std::string& reason) {
  NavUpdateRecord r;
  r.t_s = h.t.seconds();
  r.type = type;
  r.sensor = h.sensor;
  r.reason = reason;
  updates_.push_back(std::move(r));
}

template <int M>
void Ekf::Update(const char* type, const MeasurementHeader& h, const Eigen::Matrix<double, M, 1>& y,
                 const Eigen::Matrix<double, M, kN>& H, const Eigen::Matrix<double, M, M>& R) {
  NavUpdateRecord r;
  r.t_s = h.t.seconds();
  r.type = type;
  r.sensor = h.sensor;
  r.dim = M;
  r.innovation.head<M>() = y;
  const Eigen::Matrix<double, M, M> S = H * P_ * H.transpose() + R;
  // M <= 3: the closed-form inverse.
  const Eigen::Matrix<double, M, M> S_inv = S.inverse();
  r.nis = y.dot(S_inv * y);
  if (!std::isfinite(r.nis) || !(S.determinant() > 0.0) || r.nis < 0.0) {
    r.reason = "innovation covariance not positive";
  } else if (r.nis > gates_[M]) {
    r.reason = fmt::format("gate: NIS {:.1f} > {:.1f}", r.nis, gates_[M]);
  } else {
    const Eigen::Matrix<double, kN, M> K = P_ * H.transpose() * S_inv;
    x_ += K * y;
    const StateMatrix IKH = StateMatrix::Identity() - K * H;
    const StateMatrix Pn = IKH * P_ * IKH.transpose() + K * R * K.transpose();
    P_ = 0.5 * (Pn + Pn.transpose());
    r.accepted = true;
  }
  updates_.push_back(std::move(r));
}

std::string Ekf::CalcRangeToMap(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                double baseline_e_m, double baseline_n_m, double* range_m,
                                Eigen::Vector3d* normal_M, double* roughness_m) const {
  const Ellipsoid& E = Ellipsoid::Moon();
  const Geodetic g0 = E.CalcGeodetic(p);
  const Eigen::Vector3d up = E.CalcNormal(g0.lat_rad, g0.lon_rad);
  if (-d.dot(up) < 0.05) return "beam does not point down";
  const double be = std::max(baseline_e_m, map_.resolution_m());
  const double bn = std::max(baseline_n_m, map_.resolution_m());
  // The map's plane around (lat, lon): heights at +-b East and North.
  struct Plane {
    Eigen::Vector3d n_M;
    double rough = 0.0;
    bool ok = false;
  };
  // Least-squares plane through the 3 x 3 grid of heights at 0, +-b East
  // and North; the residuals' RMS is the terrain the plane leaves out.
  auto plane_at = [&](const Geodetic& g) {
    Plane pl;
    const double r_lat = E.CalcSurfaceRadius(g.lat_rad);
    const double dlat = bn / r_lat, dlon = be / (r_lat * std::max(std::cos(g.lat_rad), 1e-6));
    double h[3][3];
    double mean = 0.0, ge = 0.0, gn = 0.0;
    for (int a = -1; a <= 1; ++a) {
      for (int c = -1; c <= 1; ++c) {
        const double v = map_.CalcHeight(g.lat_rad + c * dlat, g.lon_rad + a * dlon);
        if (!std::isfinite(v)) return pl;
        h[a + 1][c + 1] = v;
        mean += v / 9.0;
        ge += a * v / (6.0 * be);
        gn += c * v / (6.0 * bn);
      }
    }
    double ss = 0.0;
    for (int a = -1; a <= 1; ++a) {
      for (int c = -1; c <= 1; ++c) {
        const double r = h[a + 1][c + 1] - (mean + ge * a * be + gn * c * bn);
        ss += r * r;
      }
    }
    const Eigen::Vector3d n_enu = Eigen::Vector3d(-ge, -gn, 1.0).normalized();
    pl.n_M = E.CalcRotationEnu(g.lat_rad, g.lon_rad) * n_enu;
    pl.rough = std::sqrt(ss / 6.0);
    pl.ok = true;
    return pl;
  };
  double s = 0.0;
  Plane pl;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d q = p + s * d;
    const Geodetic g = E.CalcGeodetic(q);
    const double hm = map_.CalcHeight(g.lat_rad, g.lon_rad);
    if (!std::isfinite(hm)) return "beam leaves the onboard map";
    const double above = g.alt_m - hm;
    pl = plane_at(g);
    if (!pl.ok) return "beam leaves the onboard map";
    if (std::abs(above) < 1e-3) break;
    s += above / std::max(-d.dot(pl.n_M), 0.05);
  }
  if (!(s > 0.0)) return "estimated position below the onboard map";
  *range_m = s;
  *normal_M = pl.n_M;
  if (roughness_m) *roughness_m = pl.rough;
  return "";
}

void Ekf::ProcessAltimeter(const AltimeterMeasurement& m) {
  if (!initialized_) return;
  if (!m.valid || !std::isfinite(m.range_m)) {
    RecordInvalid("altimeter", m, "invalid");
    return;
  }
  PropagateTo(m.t.seconds());
  const Eigen::Vector3d d = m.dir_M.normalized();
  double r = 0.0;
  Eigen::Vector3d n;
  // The plane is fitted over the horizontal 1-sigmas of the estimate: with a
  // position known to hundreds of metres the terrain's small-scale slopes say
  // nothing about where the vehicle is, and their heights enter as noise.
  const Ellipsoid& E = Ellipsoid::Moon();
  const Geodetic g = E.CalcGeodetic(x_.segment<3>(kP));
  const Eigen::Matrix3d R_ME = E.CalcRotationEnu(g.lat_rad, g.lon_rad);
  const Eigen::Matrix3d P_enu = R_ME.transpose() * P_.block<3, 3>(kP, kP) * R_ME;
  const double sigma_e = std::sqrt(std::max(P_enu(0, 0), 0.0));
  const double sigma_n = std::sqrt(std::max(P_enu(1, 1), 0.0));
  double rough = 0.0;
  const std::string why = CalcRangeToMap(x_.segment<3>(kP), d, sigma_e, sigma_n, &r, &n, &rough);
  if (!why.empty()) {
    NavUpdateRecord rec;
    rec.t_s = m.t.seconds();
    rec.type = "altimeter";
    rec.sensor = m.sensor;
    rec.dim = 1;
    rec.reason = why;
    updates_.push_back(std::move(rec));
    return;
  }
  const double scale = 1.0 + x_[kSalt];
  const double predicted = r * scale + x_[kBalt];
  Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
  // The plane's normal (terrain-relative: the slopes tell the horizontal
  // position), or the local vertical with the slopes' height change over the
  // horizontal uncertainty as noise (the default: no horizontal information
  // from one range, so no false lock on a terrain feature).
  const Eigen::Vector3d up = R_ME.col(2);
  const Eigen::Vector3d n_enu = R_ME.transpose() * n;
  const Eigen::Vector3d nh = config_.altimeter_terrain_slope ? n : up;
  const double nd = nh.dot(d);
  H.block<1, 3>(0, kP) = -scale * nh.transpose() / nd;
  H(0, kBalt) = 1.0;
  H(0, kSalt) = r;
  Eigen::Matrix<double, 1, 1> R;
  // The residual terrain error repeats from one sample to the next while the
  // ground track moves less than the horizontal uncertainty between them:
  // count it once per such stretch (its variance times the samples in it).
  const Eigen::Vector3d v_enu = R_ME.transpose() * x_.segment<3>(kV);
  const double dt_alt = last_altimeter_t_ < t_ ? t_ - last_altimeter_t_ : 0.0;
  last_altimeter_t_ = t_;
  const double moved = v_enu.head<2>().norm() * dt_alt;
  const double repeats = std::clamp(std::max(sigma_e, sigma_n) / std::max(moved, 1e-3), 1.0, 100.0);
  double var_h = config_.map_sigma_m * config_.map_sigma_m + repeats * rough * rough;
  if (!config_.altimeter_terrain_slope && n_enu.z() > 0.0) {
    const double se = n_enu.x() / n_enu.z() * sigma_e, sn = n_enu.y() / n_enu.z() * sigma_n;
    var_h += se * se + sn * sn;
  }
  R(0, 0) = m.sigma_m * m.sigma_m + var_h / (nd * nd);
  Eigen::Matrix<double, 1, 1> y;
  y(0) = m.range_m - predicted;
  Update<1>("altimeter", m, y, H, R);
}

void Ekf::ProcessVelocimeter(const VelocimeterMeasurement& m) {
  if (!initialized_) return;
  if (!m.valid || !m.v_enu_mps.allFinite()) {
    RecordInvalid("velocimeter", m, "invalid");
    return;
  }
  PropagateTo(m.t.seconds());
  const Ellipsoid& E = Ellipsoid::Moon();
  const Geodetic g = E.CalcGeodetic(x_.segment<3>(kP));
  const Eigen::Matrix3d R_ME = E.CalcRotationEnu(g.lat_rad, g.lon_rad);
  const Eigen::Vector3d v_enu = R_ME.transpose() * x_.segment<3>(kV);
  const Eigen::Vector3d scale = Eigen::Vector3d::Ones() + x_.segment<3>(kSvel);
  const Eigen::Vector3d predicted = scale.cwiseProduct(v_enu) + x_.segment<3>(kBvel);
  Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
  H.block<3, 3>(0, kV) = scale.asDiagonal() * R_ME.transpose();
  H.block<3, 3>(0, kBvel).setIdentity();
  H.block<3, 3>(0, kSvel) = v_enu.asDiagonal();
  const Eigen::Matrix3d R = m.sigma_mps.cwiseAbs2().asDiagonal();
  Update<3>("velocimeter", m, Eigen::Vector3d(m.v_enu_mps - predicted), H, R);
}

void Ekf::ProcessTrnFix(const TrnFixMeasurement& m) {
  if (!initialized_) return;
  if (!m.valid || !m.p_MS_M.allFinite()) {
    RecordInvalid("trn", m, m.reason.empty() ? "invalid" : m.reason);
    return;
  }
  if (!m.cov_p_M.allFinite()) {
    RecordInvalid("trn", m, "fix without a covariance");
    return;
  }
  PropagateTo(m.t.seconds());
  // The vehicle position from the camera's, with the lever arm on the last
  // known attitude.
  const Eigen::Vector3d z = m.p_MS_M - R_MB_ * m.p_BS_B;
  Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
  H.block<3, 3>(0, kP).setIdentity();
  const Eigen::Matrix3d R = 0.5 * (m.cov_p_M + m.cov_p_M.transpose());
  Update<3>("trn", m, Eigen::Vector3d(z - x_.segment<3>(kP)), H, R);
}

}  // namespace trnsim
